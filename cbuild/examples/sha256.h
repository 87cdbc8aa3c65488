/* sha256.h — the SHA-256 (FIPS 180-4) of a file: pycoop_rt_loop checks a model library with it
 * before loading it (a truncated library would crash the process when mapped). */
#ifndef PYCOOP_SHA256_H
#define PYCOOP_SHA256_H

/* The size (bytes) and SHA-256 (64 lower-case hex digits and a NUL) of the file at `path`.
 * Returns 0, or -1 with errno set when it cannot be opened or read. */
int pycoop_sha256_file(const char *path, long *size, char hex[65]);

#endif
