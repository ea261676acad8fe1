/* Bench stand-in for the firmware's log.h (see README.md): registrations expand to nothing. */
#ifndef BENCH_FW_LOG_H
#define BENCH_FW_LOG_H
#define LOG_GROUP_START(group)
#define LOG_GROUP_STOP(group)
#define LOG_ADD(type, name, address)
#define LOG_ADD_CORE(type, name, address)
#endif
