/* The standalone replay main shared by the harnesses (built with -DASH_FUZZ_MAIN under gcc's
   address and undefined-behaviour sanitizers): runs LLVMFuzzerTestOneInput on each file given,
   or on each file in each directory given (names starting with '.' skipped), so the committed
   corpora and crash reproducers are replayed even where clang and libFuzzer are missing.
   A path that cannot be read is an error: a replay that silently ran nothing proves nothing. */
#include <dirent.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Replays one file; 0 if it cannot be read. Inputs are copied into a buffer of their exact
   size so that ASan catches a read past the end, as under libFuzzer. */
static int fz_replay_file(const char *path)
{
    FILE *f = fopen(path, "rb");
    uint8_t *buf;
    long n;
    if (!f) return 0;
    if (fseek(f, 0, SEEK_END) != 0 || (n = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0) { fclose(f); return 0; }
    buf = (uint8_t *)malloc(n > 0 ? (size_t)n : 1);
    if (!buf || fread(buf, 1, (size_t)n, f) != (size_t)n) { free(buf); fclose(f); return 0; }
    fclose(f);
    LLVMFuzzerTestOneInput(buf, (size_t)n);
    free(buf);
    return 1;
}

int main(int argc, char **argv)
{
    int i, count = 0;
    for (i = 1; i < argc; i++) {
        DIR *dir = opendir(argv[i]);
        struct dirent *e;
        char path[4096];
        if (!dir) {
            if (!fz_replay_file(argv[i])) { fprintf(stderr, "cannot read %s\n", argv[i]); return 2; }
            count++;
            continue;
        }
        while ((e = readdir(dir)) != NULL) {
            if (e->d_name[0] == '.') continue;
            snprintf(path, sizeof path, "%s/%s", argv[i], e->d_name);
            if (!fz_replay_file(path)) { fprintf(stderr, "cannot read %s\n", path); closedir(dir); return 2; }
            count++;
        }
        closedir(dir);
    }
    printf("replayed %d inputs without a crash\n", count);
    return 0;
}
