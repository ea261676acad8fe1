/* Bench stand-in for the firmware's generated autoconf.h (see README.md): the out-of-tree controller enabled. */
#ifndef BENCH_FW_AUTOCONF_H
#define BENCH_FW_AUTOCONF_H
#define CONFIG_CONTROLLER_OOT 1
#endif
