/* pyco FMI 2 glue: the logger call shared by the plant glue (fmi2.c) and the part glue
 * (part/part_fmi2.c).  Included by each glue's one translation unit, so it is static. */
#ifndef PYCO_FMI2_LOG_H
#define PYCO_FMI2_LOG_H

#include <stddef.h>
#include "fmi2Functions.h"

/* The FMI 2 logger is printf-like, but many environments (FMPy among them) print the format
   without expanding it: pass the message itself as the format, with every '%' doubled. */
static void fmi2_log_message(const fmi2CallbackFunctions *cb, fmi2String name, fmi2Status status,
                             const char *category, const char *message) {
    char escaped[2048];
    size_t i = 0;
    if (!cb || !cb->logger) return;
    for (; *message && i + 2 < sizeof(escaped); message++) {
        if (*message == '%') escaped[i++] = '%';
        escaped[i++] = *message;
    }
    escaped[i] = '\0';
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-security"
#endif
    cb->logger(cb->componentEnvironment, name, status, category, escaped);
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif
}

#endif
