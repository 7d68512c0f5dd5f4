/* Measurement tool (not used by the generator): pin the ISA of every Embree device a process
 * creates, to measure how Embree's kernels change the references (measure_isa_spread.sh).
 *
 * Neither Embree copy reads a configuration file and neither caller passes an ISA, so the only
 * way in is the device's config string. Preloaded with LD_PRELOAD, this library interposes
 * rtcNewDevice (Embree 4, as embreex calls it) and Mitsuba's namespaced Embree 3 entry point
 * mitsuba::rtcNewDevice, appends $EMBREE_EXTRA_CONFIG (e.g. "isa=avx2,verbose=1") to the config
 * and calls the real function.
 *
 *   cc -O2 -shared -fPIC -o embree_isa_shim.so embree_isa_shim.c -ldl
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <link.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The caller's config with $EMBREE_EXTRA_CONFIG appended (comma-separated). */
static const char *with_extra(const char *cfg, char *buf, size_t n) {
    const char *extra = getenv("EMBREE_EXTRA_CONFIG");
    if (!extra || !*extra)
        return cfg;
    snprintf(buf, n, "%s%s%s", cfg ? cfg : "", (cfg && *cfg) ? "," : "", extra);
    fprintf(stderr, "[embree_isa_shim] rtcNewDevice(\"%s\")\n", buf);
    return buf;
}

struct find { const char *part; char path[4096]; };

static int find_cb(struct dl_phdr_info *info, size_t size, void *data) {
    struct find *f = data;
    (void)size;
    if (info->dlpi_name && strstr(info->dlpi_name, f->part)) {
        snprintf(f->path, sizeof f->path, "%s", info->dlpi_name);
        return 1;
    }
    return 0;
}

/* The real entry point. Python loads both libraries with RTLD_LOCAL, so RTLD_NEXT cannot see
 * them: find the loaded library by name and look the symbol up in it. */
static void *real_symbol(const char *libpart, const char *sym) {
    struct find f = {libpart, ""};
    dl_iterate_phdr(find_cb, &f);
    void *h = f.path[0] ? dlopen(f.path, RTLD_NOLOAD | RTLD_LAZY) : NULL;
    void *p = h ? dlsym(h, sym) : NULL;
    if (!p) {
        fprintf(stderr, "[embree_isa_shim] %s not found in a loaded %s\n", sym, libpart);
        abort();
    }
    return p;
}

void *rtcNewDevice(const char *cfg) {
    static void *(*real)(const char *);
    char buf[1024];
    if (!real)
        real = (void *(*)(const char *))real_symbol("libembree4", "rtcNewDevice");
    return real(with_extra(cfg, buf, sizeof buf));
}

void *mitsuba_rtcNewDevice(const char *cfg) __asm__("_ZN7mitsuba12rtcNewDeviceEPKc");
void *mitsuba_rtcNewDevice(const char *cfg) {
    static void *(*real)(const char *);
    char buf[1024];
    if (!real)
        real = (void *(*)(const char *))real_symbol("libembree3", "_ZN7mitsuba12rtcNewDeviceEPKc");
    return real(with_extra(cfg, buf, sizeof buf));
}
