/* The least a process spends to write files the way `magdamp run` writes its outputs, for
 * scripts/bench_engine.py: start up (an empty C program's cost), create the output directory,
 * then for each file write SIZE bytes to NAME.partial in 64 KiB write() calls (the recorder's
 * buffer), fsync, close and rename it to NAME. The bytes are a constant: the kernel's cost of
 * taking them does not depend on what they say.
 *
 *     bench_write_floor DIR NAME SIZE [NAME SIZE ...]
 */
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static char block[65536];

static int fail(const char *what, const char *path) {
    fprintf(stderr, "bench_write_floor: %s %s: %s\n", what, path, strerror(errno));
    return 1;
}

int main(int argc, char **argv) {
    if (argc < 4 || argc % 2 != 0) {
        fprintf(stderr, "usage: bench_write_floor DIR NAME SIZE [NAME SIZE ...]\n");
        return 2;
    }
    const char *dir = argv[1];
    if (mkdir(dir, 0777) != 0 && errno != EEXIST) return fail("mkdir", dir);
    memset(block, '7', sizeof block);
    for (int i = 2; i + 1 < argc; i += 2) {
        char path[4096], partial[4096];
        char *end;
        long long left = strtoll(argv[i + 1], &end, 10);
        if (*end != '\0' || left < 0) {
            fprintf(stderr, "bench_write_floor: SIZE %s: not a byte count\n", argv[i + 1]);
            return 2;
        }
        snprintf(path, sizeof path, "%s/%s", dir, argv[i]);
        snprintf(partial, sizeof partial, "%s.partial", path);
        int fd = open(partial, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
        if (fd < 0) return fail("open", partial);
        while (left > 0) {
            size_t n = left < (long long)sizeof block ? (size_t)left : sizeof block;
            ssize_t wrote = write(fd, block, n);
            if (wrote < 0) {
                if (errno == EINTR) continue;
                return fail("write", partial);
            }
            left -= wrote;
        }
        if (fsync(fd) != 0) return fail("fsync", partial);
        if (close(fd) != 0) return fail("close", partial);
        if (rename(partial, path) != 0) return fail("rename", path);
    }
    return 0;
}
