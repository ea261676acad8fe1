/* Stand-in for the firmware's generated build/include/generated/autoconf.h (host tests). */
#ifndef FQ_STANDIN_AUTOCONF_H
#define FQ_STANDIN_AUTOCONF_H
#define CONFIG_PLATFORM_CF2 1
#define CONFIG_CONTROLLER_OOT 1
#define CONFIG_ENABLE_THRUST_BAT_COMPENSATED 1
#define CONFIG_CRAZYFLIE_21_PLUS 1
#endif
