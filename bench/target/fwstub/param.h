/* Bench stand-in for the firmware's param.h (see README.md): registrations expand to nothing. */
#ifndef BENCH_FW_PARAM_H
#define BENCH_FW_PARAM_H
#define PARAM_GROUP_START(group)
#define PARAM_GROUP_STOP(group)
#define PARAM_ADD(type, name, address)
#define PARAM_ADD_CORE(type, name, address)
#endif
