/* QEMU TCG plugin (API v1, QEMU 7.2): where the instructions go, by address.
 * Counts the instructions of every translation block executed between a pass
 * through PC==start and the next pass through PC==stop (like markcount), and at
 * exit writes one line per block start: "0xADDR COUNT" to the file given by
 * out=PATH. scripts/count-instructions.sh maps the addresses to functions with
 * llvm-nm. The markers are functions, so each starts a block of its own.
 * usage: -plugin ./libprofile.so,start=0x1234,stop=0x1240,out=/tmp/prof.txt */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <stdbool.h>

typedef uint64_t qemu_plugin_id_t;
typedef struct { const char *target_name; struct { int min, cur; } version;
                 bool system_emulation; union { struct { int smp_vcpus, max_vcpus; } system; }; } qemu_info_t;
struct qemu_plugin_tb; struct qemu_plugin_insn;
enum qemu_plugin_cb_flags { QEMU_PLUGIN_CB_NO_REGS };
typedef void (*tb_trans_cb_t)(qemu_plugin_id_t, struct qemu_plugin_tb *);
typedef void (*vcpu_udata_cb_t)(unsigned int, void *);
typedef void (*udata_cb_t)(qemu_plugin_id_t, void *);
void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t, tb_trans_cb_t);
void qemu_plugin_register_vcpu_tb_exec_cb(struct qemu_plugin_tb *, vcpu_udata_cb_t, enum qemu_plugin_cb_flags, void *);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb *);
uint64_t qemu_plugin_tb_vaddr(const struct qemu_plugin_tb *);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t, udata_cb_t, void *);

__attribute__((visibility("default"))) int qemu_plugin_version = 1;

#define SLOTS 65536
struct block { uint64_t pc, n, count; };
static struct block blocks[SLOTS];
static uint64_t start_pc = ~0ull, stop_pc = ~0ull;
static int in_window;
static char out_path[512] = "profile.txt";

/* one slot per block start (open addressing; retranslations share it) */
static struct block *slot(uint64_t pc, uint64_t n) {
    uint64_t h = (pc * 0x9E3779B97F4A7C15ull) >> 48;
    for (;;) {
        struct block *b = &blocks[h % SLOTS];
        if (b->n == 0) { b->pc = pc; b->n = n; return b; }
        if (b->pc == pc && b->n == n) return b;
        h++;
    }
}

static void on_tb(unsigned int vcpu, void *ud) {
    (void)vcpu;
    struct block *b = ud;
    if (b->pc == start_pc) in_window = 1;
    if (in_window) b->count++;
    if (b->pc == stop_pc) in_window = 0;
}

static void tb_trans(qemu_plugin_id_t id, struct qemu_plugin_tb *tb) {
    (void)id;
    size_t n = qemu_plugin_tb_n_insns(tb);
    uint64_t pc = qemu_plugin_tb_vaddr(tb);
    struct block *b = slot(pc, n);
    qemu_plugin_register_vcpu_tb_exec_cb(tb, on_tb, QEMU_PLUGIN_CB_NO_REGS, b);
}

static void at_exit(qemu_plugin_id_t id, void *p) {
    (void)id; (void)p;
    FILE *f = fopen(out_path, "w");
    if (!f) return;
    for (size_t i = 0; i < SLOTS; i++)
        if (blocks[i].count)
            fprintf(f, "0x%llx %llu\n", (unsigned long long)blocks[i].pc,
                    (unsigned long long)(blocks[i].count * blocks[i].n));
    fclose(f);
}

__attribute__((visibility("default")))
int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t *info, int argc, char **argv) {
    (void)info;
    for (int i = 0; i < argc; i++) {
        if (!strncmp(argv[i], "start=", 6)) start_pc = strtoull(argv[i] + 6, NULL, 0) & ~1ull;
        else if (!strncmp(argv[i], "stop=", 5)) stop_pc = strtoull(argv[i] + 5, NULL, 0) & ~1ull;
        else if (!strncmp(argv[i], "out=", 4)) snprintf(out_path, sizeof out_path, "%s", argv[i] + 4);
    }
    qemu_plugin_register_vcpu_tb_trans_cb(id, tb_trans);
    qemu_plugin_register_atexit_cb(id, at_exit, NULL);
    return 0;
}
