// Controller8080 as a native FMU: the thesis's control law as 8080 machine code on the z80 package's i8080 core.
//
// The same machine as controller_fmu/cpu.py + firmware_runner.py + controller8080_fmu.py, step for step, so
// that every output is bit-identical to the pythonfmu Controller8080:
// - the core is z80.h's i8080_executor (the header the z80 Python package is built from, same version);
// - memory, registers and interrupt flip-flops sit in one plain struct (cpu.py's z80 state image), the
//   256 + 256 port latches beside it; IN/OUT read and write the latches;
// - RST 7 is delivered by hand as in Machine8080.interrupt: push PC, jump to 38H, IFF off, 11 T-states
//   charged to the run;
// - exact_timing: the core charges MOV r,M / MOV M,r 8 T-states (data sheet 7) and XCHG 5 (data sheet 4);
//   each executed instance is counted and one T-state subtracted (cpu.py does it with breakpoints);
// - A/D quantisation (nearest count, halves away from zero, saturated) and the RATEK write as channels.py.
// All numbers come from controller_model.h, generated from the Python tables at build time.
//
// Everything a step changes is in controller_state, so copying it is a complete FMU state (the glue does).

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>

#ifdef _WIN32
#include <sys/stat.h>
#else
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#endif

#include "z80.h"

#include "fmi2_glue.h"
#include "controller_model.h"

namespace {

// The CPU: z80.h's object_state layout for the i8080 minus the Python extension's tick bookkeeping.
struct cpu_state {
    uint8_t b, c, d, e, h, l, f, a;
    uint16_t pc, sp, wz, last_read_addr;
    uint8_t iff, int_disabled, halted, pad;
    uint8_t memory[0x10000];
};

// One 8080 with its port latches (cpu.py's Machine8080).
struct core_state {
    cpu_state cpu;
    uint8_t in_ports[256];
    uint8_t out_ports[256];
    uint64_t total_t_states;
    uint32_t pending_t_states;   // the RST acknowledge, charged to the next run
    uint32_t datasheet;          // exact_timing at initialisation (the gain computer: always data sheet)
};

// gain_source = "computed": the second 8080 and its schedule (controller_fmu/gain_computer.py's
// GainComputer, field for field), and the common clock's sample count (controller8080_fmu.py).
struct gain_computer_state {
    core_state core;
    int64_t clock;               // T-states: how far the gain computer has run
    int64_t post_due;            // T-state time the solution in flight posts, -1 for none
    int64_t solutions;           // solutions posted
    int64_t last_solution_t_states;
    int64_t pending_t_states;    // of the solution in flight
    int64_t samples;             // samples taken by the FMU
    int64_t sample_t_states;     // round(sample_period * clock_frequency)
    uint32_t active, started, posted_pc, pad;
    uint8_t window[CTL_GC_WINDOW_SIZE];
    uint8_t pending[CTL_GC_WINDOW_SIZE];
};

struct controller_state : core_state {
    gain_computer_state gc;
};

// The i8080 machine over a controller_state: z80.h calls these hooks for every register, bus and tick.
class machine : public z80::i8080_executor<z80::i8080_decoder<z80::root<machine>>> {
public:
    using fast_u8 = z80::fast_u8;
    using fast_u16 = z80::fast_u16;

    explicit machine(core_state &s) : s_(s), cpu_(s.cpu) {}

    uint64_t ticks = 0;

    fast_u8 on_get_b() const { return cpu_.b; }
    void on_set_b(fast_u8 n) { cpu_.b = static_cast<uint8_t>(n); }
    fast_u8 on_get_c() const { return cpu_.c; }
    void on_set_c(fast_u8 n) { cpu_.c = static_cast<uint8_t>(n); }
    fast_u8 on_get_d() const { return cpu_.d; }
    void on_set_d(fast_u8 n) { cpu_.d = static_cast<uint8_t>(n); }
    fast_u8 on_get_e() const { return cpu_.e; }
    void on_set_e(fast_u8 n) { cpu_.e = static_cast<uint8_t>(n); }
    fast_u8 on_get_h() const { return cpu_.h; }
    void on_set_h(fast_u8 n) { cpu_.h = static_cast<uint8_t>(n); }
    fast_u8 on_get_l() const { return cpu_.l; }
    void on_set_l(fast_u8 n) { cpu_.l = static_cast<uint8_t>(n); }
    fast_u8 on_get_a() const { return cpu_.a; }
    void on_set_a(fast_u8 n) { cpu_.a = static_cast<uint8_t>(n); }
    fast_u8 on_get_f() const { return cpu_.f; }
    void on_set_f(fast_u8 n) { cpu_.f = static_cast<uint8_t>(n); }

    fast_u16 on_get_bc() const { return z80::make16(cpu_.b, cpu_.c); }
    void on_set_bc(fast_u16 n) { split(cpu_.b, cpu_.c, n); }
    fast_u16 on_get_de() const { return z80::make16(cpu_.d, cpu_.e); }
    void on_set_de(fast_u16 n) { split(cpu_.d, cpu_.e, n); }
    fast_u16 on_get_hl() const { return z80::make16(cpu_.h, cpu_.l); }
    void on_set_hl(fast_u16 n) { split(cpu_.h, cpu_.l, n); }
    fast_u16 on_get_af() const { return z80::make16(cpu_.a, cpu_.f); }
    void on_set_af(fast_u16 n) { split(cpu_.a, cpu_.f, n); }

    fast_u16 on_get_pc() const { return cpu_.pc; }
    void on_set_pc(fast_u16 n) { cpu_.pc = static_cast<uint16_t>(n); }
    fast_u16 on_get_sp() const { return cpu_.sp; }
    void on_set_sp(fast_u16 n) { cpu_.sp = static_cast<uint16_t>(n); }
    fast_u16 on_get_wz() const { return cpu_.wz; }
    void on_set_wz(fast_u16 n) { cpu_.wz = static_cast<uint16_t>(n); }
    fast_u16 on_get_last_read_addr() const { return cpu_.last_read_addr; }
    void on_set_last_read_addr(fast_u16 n) { cpu_.last_read_addr = static_cast<uint16_t>(n); }

    bool on_is_int_disabled() const { return cpu_.int_disabled != 0; }
    void on_set_is_int_disabled(bool f) { cpu_.int_disabled = f; }
    bool on_is_halted() const { return cpu_.halted != 0; }
    void on_set_is_halted(bool f) { cpu_.halted = f; }
    bool on_get_iff() const { return cpu_.iff != 0; }
    void on_set_iff(bool f) { cpu_.iff = f; }

    void on_ex_de_hl_regs() {
        std::swap(cpu_.d, cpu_.h);
        std::swap(cpu_.e, cpu_.l);
    }

    fast_u8 on_read(fast_u16 addr) { return cpu_.memory[addr & 0xFFFF]; }
    void on_write(fast_u16 addr, fast_u8 n) { cpu_.memory[addr & 0xFFFF] = static_cast<uint8_t>(n); }
    // the i8080 core passes the 8-bit port number (IN n / OUT n)
    fast_u8 on_input(fast_u16 port) { return s_.in_ports[port & 0xFF]; }
    void on_output(fast_u16 port, fast_u8 n) { s_.out_ports[port & 0xFF] = static_cast<uint8_t>(n); }

    void on_tick(unsigned t) { ticks += t; }

private:
    static void split(uint8_t &hi, uint8_t &lo, fast_u16 n) {
        hi = static_cast<uint8_t>(z80::get_high8(n));
        lo = static_cast<uint8_t>(z80::get_low8(n));
    }
    core_state &s_;
    cpu_state &cpu_;
};

// Opcodes the core charges one T-state more than the data sheet (controller_fmu/i8080.py).
struct quirk_table {
    bool extra[256] = {};
    quirk_table() {
        for (unsigned op : CTL_EXTRA_T_STATE_OPCODES) extra[op] = true;
    }
};
const quirk_table QUIRKS;

// Machine8080.run: run until a HLT executes; false (message in why) when the budget is used up first.
bool run_to_halt(core_state &s, uint32_t budget, uint32_t *t_states, char *why, size_t size) {
    if (s.cpu.halted) {
        std::snprintf(why, size, "CPU is halted at 0x%04x; deliver an interrupt() first", s.cpu.pc);
        return false;
    }
    machine m(s);
    uint32_t quirks = 0;
    for (;;) {
        uint8_t op = s.cpu.memory[s.cpu.pc];   // the 8080 has no prefixes: this byte is what executes
        m.on_step();
        if (m.ticks >= budget) {
            std::snprintf(why, size, "program exceeded its budget of %u T-states (PC=0x%04x)", budget,
                          s.cpu.pc);
            return false;
        }
        if (op == CTL_HLT) break;
        if (s.datasheet && QUIRKS.extra[op]) ++quirks;
    }
    *t_states = static_cast<uint32_t>(m.ticks) - quirks + s.pending_t_states;
    s.pending_t_states = 0;
    s.total_t_states += *t_states;
    return true;
}

// Machine8080.interrupt(7): accepted only with interrupts enabled and not right after EI.
bool interrupt(core_state &s, unsigned n) {
    cpu_state &cpu = s.cpu;
    if (!cpu.iff || cpu.int_disabled) return false;
    uint16_t sp = static_cast<uint16_t>(cpu.sp - 2);
    cpu.memory[sp] = static_cast<uint8_t>(cpu.pc & 0xFF);
    cpu.memory[static_cast<uint16_t>(sp + 1)] = static_cast<uint8_t>(cpu.pc >> 8);
    cpu.sp = sp;
    cpu.pc = static_cast<uint16_t>(8 * n);
    cpu.iff = 0;
    cpu.halted = 0;
    s.pending_t_states += CTL_RST_T_STATES;
    return true;
}

// channels.Channel.word: nearest count (halves away from zero; int() truncates toward zero), saturated.
int adc_word(double value, double lsb) {
    double scaled = value / lsb;
    // Beyond +-2^20 counts the word saturates whatever the rounding: clamp first, so that no value converts
    // out of long long's range (undefined behaviour) and NaN (refused before it gets here) gives the zero word.
    const double beyond = 1048576.0;
    if (std::isnan(scaled)) scaled = 0.0;
    scaled = scaled > beyond ? beyond : (scaled < -beyond ? -beyond : scaled);
    long long counts = scaled >= 0.0 ? static_cast<long long>(scaled + 0.5)
                                     : -static_cast<long long>(0.5 - scaled);
    long long w = counts + CTL_ZERO_WORD;
    return w < 0 ? 0 : (w > 0xFFFF ? 0xFFFF : static_cast<int>(w));
}

// channels.Channel.word of a wrapping channel (the heading, a binary angle): nearest count, modulo 2^16.
int heading_word(double value) {
    double scaled = value / CTL_HEADING_LSB;
    // |value| is at most channels.PLAUSIBLE_FACTOR turns (refused beyond): far inside long long's range
    if (std::isnan(scaled)) scaled = 0.0;
    long long counts = scaled >= 0.0 ? static_cast<long long>(scaled + 0.5)
                                     : -static_cast<long long>(0.5 - scaled);
    return static_cast<int>((counts + CTL_ZERO_WORD) & 0xFFFF);
}

// controller8080_fmu._index_word: an Integer selector as 8000H + value, saturated.
int index_word(int value) {
    long long w = static_cast<long long>(value) + CTL_ZERO_WORD;
    return w < 0 ? 0 : (w > 0xFFFF ? 0xFFFF : static_cast<int>(w));
}

// fp24.from_float: nearest float24, ties away from zero; saturates and flushes like the firmware.
void fp24_from_float(double value, uint8_t out[3]) {
    out[0] = out[1] = out[2] = 0;
    if (value == 0.0) return;
    int exp2;
    double frac = std::frexp(std::fabs(value), &exp2);
    long mantissa = static_cast<long>(std::floor(frac * 65536.0 + 0.5));
    int exponent = exp2 + CTL_FP24_BIAS;
    if (mantissa == 0x10000) { mantissa = 0x8000; ++exponent; }
    if (mantissa == 0 || exponent < 0) return;
    if (exponent > CTL_FP24_MAX_EXP) { mantissa = 0xFFFF; exponent = CTL_FP24_MAX_EXP; }
    out[0] = static_cast<uint8_t>(mantissa >> 8);
    out[1] = static_cast<uint8_t>(mantissa & 0xFF);
    out[2] = static_cast<uint8_t>((value < 0 ? 0x80 : 0) | exponent);
}

unsigned word_at(const uint8_t *ports, unsigned port) { return ports[port] | ports[port + 1] << 8; }

// fp24.to_float: (-1)^sign * mantissa * 2^(exponent - 64 - 16), exact in a double.
double fp24_to_float(const uint8_t x[3]) {
    if (x[0] == 0) return 0.0;
    double m = std::ldexp(static_cast<double>(x[0] << 8 | x[1]), (x[2] & 0x7F) - CTL_FP24_BIAS - 16);
    return (x[2] & 0x80) ? -m : m;
}

// GainComputer.advance: post the solution in flight if it ends by `now`.
void gc_advance(gain_computer_state &g, int64_t now) {
    if (g.post_due >= 0 && g.post_due <= now) {
        std::memcpy(g.window, g.pending, CTL_GC_WINDOW_SIZE);
        g.solutions += 1;
        g.last_solution_t_states = g.pending_t_states;
        g.clock = g.post_due;
        g.post_due = -1;
    }
}

// GainComputer.sample: post what ends by `now`, latch the inputs (A/D words, control CPU order), and
// unless a solution is running wake the gain computer; false with a message in why.
bool gc_sample(gain_computer_state &g, int64_t now, const int *words, char *why, size_t size) {
    gc_advance(g, now);
    for (int k : CTL_GC_INPUT_INDEX) {
        g.core.in_ports[CTL_FIRST_ADC_PORT + 2 * k] = static_cast<uint8_t>(words[k] & 0xFF);
        g.core.in_ports[CTL_FIRST_ADC_PORT + 2 * k + 1] = static_cast<uint8_t>(words[k] >> 8);
    }
    if (g.post_due >= 0) return true;
    if (now < g.clock) {
        std::snprintf(why, size, "gain computer: sample at %lld T-states is before its clock %lld",
                      static_cast<long long>(now), static_cast<long long>(g.clock));
        return false;
    }
    g.clock = now;
    if (!g.started) {
        g.started = 1;
    } else if (!interrupt(g.core, CTL_SAMPLING_RST)) {
        std::snprintf(why, size, "gain computer: idle but refuses the sample interrupt");
        return false;
    }
    uint32_t t_states = 0;
    char inner[192];
    if (!run_to_halt(g.core, CTL_GC_SOLUTION_BUDGET, &t_states, inner, sizeof inner)) {
        std::snprintf(why, size, "gain computer stopped without halting: %s", inner);
        return false;
    }
    if (g.core.cpu.pc == g.posted_pc) {
        g.post_due = now + t_states;
        g.pending_t_states = t_states;
        std::memcpy(g.pending, &g.core.cpu.memory[CTL_GC_WINDOW], CTL_GC_WINDOW_SIZE);
    } else {
        g.clock = now + t_states;
    }
    return true;
}

// The ROM image named by the parameters into rom (size in *length); false with a message naming the parameter.
// The file `name` opened for reading if it is a regular file; nullptr if it cannot be opened, or (with
// *regular false) if it is a folder, FIFO or device. POSIX: opened without blocking and checked on the open
// file, since fopen of a FIFO waits for a writer for ever (the host hangs) and /dev/zero never ends.
static FILE *open_regular(const char *name, bool *regular) {
    *regular = true;
#ifdef _WIN32
    struct _stat64 info;
    if (_stat64(name, &info) == 0 && (info.st_mode & _S_IFMT) != _S_IFREG) {
        *regular = false;
        return nullptr;
    }
    return std::fopen(name, "rb");
#else
    int fd = open(name, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) return nullptr;
    struct stat info;
    if (fstat(fd, &info) != 0 || !S_ISREG(info.st_mode)) {
        *regular = false;
        close(fd);
        return nullptr;
    }
    FILE *fp = fdopen(fd, "rb");
    if (fp == nullptr) close(fd);
    return fp;
#endif
}

// The ROM file `file` (shown as what + name) into rom; false with a message.
bool read_file(glue_instance *inst, const char *file, const char *what, const char *name, uint8_t *rom,
               size_t *length) {
    bool regular = true;
    FILE *fp = open_regular(file, &regular);
    if (!regular) {
        glue_log(inst, fmi2Error, "logStatusError", "fmi2ExitInitializationMode: %s%s': not a regular file (a "
                 "folder, FIFO or device); give a ROM image file", what, name);
        return false;
    }
    if (fp == nullptr) {
        glue_log(inst, fmi2Error, "logStatusError", "fmi2ExitInitializationMode: %s%s': no such ROM image file "
                 "(or not readable)", what, name);
        return false;
    }
    // one byte more than allowed tells a file that is too long
    size_t n = std::fread(rom, 1, CTL_ROM_MAX + 1, fp);
    bool read_error = std::ferror(fp) != 0;
    std::fclose(fp);
    if (read_error || n == 0 || n > CTL_ROM_MAX) {
        glue_log(inst, fmi2Error, "logStatusError", "fmi2ExitInitializationMode: %s%s': %s", what, name,
                 read_error ? "cannot read it" : n == 0 ? "the ROM image is empty; expected 1..32768 bytes"
                                                        : "the ROM image is over 32768 bytes");
        return false;
    }
    *length = n;
    return true;
}

// gain_source: 0 "table", 1 "computed", -1 unknown (logged)
int gain_source(glue_instance *inst) {
    const char *source = glue_values(inst)[CTL_VR_GAIN_SOURCE].s;
    if (std::strcmp(source, "table") == 0) return 0;
    if (std::strcmp(source, "computed") == 0) return 1;
    glue_log(inst, fmi2Error, "logStatusError", "fmi2ExitInitializationMode: parameter 'gain_source' = '%s' is "
             "unknown; use 'table' or 'computed'", source);
    return -1;
}

bool read_rom(glue_instance *inst, uint8_t *rom, size_t *length, bool computed) {
    glue_value *v = glue_values(inst);
    const char *firmware = v[CTL_VR_FIRMWARE].s;
    char path[4096];
    const char *file = firmware;
    const char *estimator = v[CTL_VR_RATE_ESTIMATOR].s;
    int which = -1;
    for (int i = 0; i < CTL_N_RATE_ESTIMATORS; ++i)
        if (std::strcmp(estimator, CTL_RATE_ESTIMATORS[i]) == 0) which = i;
    if (which < 0) {
        glue_log(inst, fmi2Error, "logStatusError", "fmi2ExitInitializationMode: parameter 'rate_estimator' = "
                 "'%s' is unknown; use one of %s", estimator, CTL_RATE_ESTIMATOR_LIST);
        return false;
    }
    if (firmware[0] == '\0') {
        const char *gains = v[CTL_VR_GAINS].s;
        bool known = false;
        for (const char *variant : CTL_GAIN_VARIANTS) known = known || std::strcmp(gains, variant) == 0;
        if (!known) {
            glue_log(inst, fmi2Error, "logStatusError", "fmi2ExitInitializationMode: parameter 'gains' = '%s' "
                     "is unknown; use one of %s", gains, CTL_GAIN_VARIANT_LIST);
            return false;
        }
        if (glue_resources(inst) == NULL) {
            glue_log(inst, fmi2Error, "logStatusError", "fmi2ExitInitializationMode: the bundled ROM '%s' is in "
                     "the FMU's resources, and the host gave no usable fmuResourceLocation", gains);
            return false;
        }
        // channels.rom_name: the 5-point ROMs have no suffix, the Kalman ones "_kalman";
        // gain_source = "computed": gain_computer.computed_rom_names (the same suffixes)
        if (computed)
            std::snprintf(path, sizeof path, "%s/%s/controller_computed_%s%s.bin", glue_resources(inst),
                          CTL_GC_BUNDLE_DIR, gains, CTL_RATE_ESTIMATOR_SUFFIXES[which]);
        else
            std::snprintf(path, sizeof path, "%s/controller_%s%s.bin", glue_resources(inst), gains,
                          CTL_RATE_ESTIMATOR_SUFFIXES[which]);
        file = path;
    }
    if (computed && firmware[0]) {
        glue_log(inst, fmi2Error, "logStatusError", "fmi2ExitInitializationMode: parameter 'gain_source' = "
                 "'computed' needs the bundled ROMs; parameter 'firmware' = '%s' must be empty", firmware);
        return false;
    }
    const char *what = firmware[0] ? "parameter 'firmware' = '" : "bundled ROM '";
    const char *name = firmware[0] ? firmware : path;
    return read_file(inst, file, what, name, rom, length);
}

fmi2Status controller_initialize(glue_instance *inst) {
    controller_state &s = *static_cast<controller_state *>(glue_state(inst));
    glue_value *v = glue_values(inst);
    size_t length = 0;
    // the scratch buffer holds the ROM while it is checked (no allocation per instance)
    uint8_t *rom = static_cast<uint8_t *>(glue_scratch(inst));
    int source = gain_source(inst);
    if (source < 0 || !read_rom(inst, rom, &length, source == 1)) return fmi2Error;
    std::memset(&s, 0, sizeof s);
    s.cpu.f = 2;                            // the z80 package's power-on F (bit 1 is always set on the 8080)
    std::memcpy(s.cpu.memory, rom, length);
    s.cpu.sp = CTL_STACK_TOP;
    s.cpu.pc = 0;
    s.datasheet = v[CTL_VR_EXACT_TIMING].i != 0;
    const char *rom_name = v[CTL_VR_FIRMWARE].s[0] ? v[CTL_VR_FIRMWARE].s : v[CTL_VR_GAINS].s;
    const char *what = v[CTL_VR_FIRMWARE].s[0] ? "parameter 'firmware' = " : "bundled ROM ";
    char why[256];
    uint32_t t_states;
    if (!run_to_halt(s, CTL_INIT_BUDGET, &t_states, why, sizeof why)) {
        glue_log(inst, fmi2Error, "logStatusError", "fmi2ExitInitializationMode: %s'%s': the ROM did not reach "
                 "its idle HLT after reset: %s (not a controller ROM?)", what, rom_name, why);
        return fmi2Error;
    }
    if (!s.cpu.iff) {
        glue_log(inst, fmi2Error, "logStatusError", "fmi2ExitInitializationMode: %s'%s': the ROM stopped at "
                 "0x%04x after reset without EI / HLT (not a controller ROM?)", what, rom_name, s.cpu.pc);
        return fmi2Error;
    }
    // RATEK: K = 1 / (70 h), written by the host after reset (firmware_runner.ControllerMachine)
    double k = 1.0 / (CTL_DERIVATIVE_DIVISOR * v[CTL_VR_SAMPLE_PERIOD].r);
    fp24_from_float(k, &s.cpu.memory[CTL_RAM_RATE_SCALE]);
    if (source == 1) {                      // the gain computer: its ROM at 0000H, reset, data-sheet timing
        gain_computer_state &g = s.gc;
        const char *gains = v[CTL_VR_GAINS].s;
        char path[4096];
        std::snprintf(path, sizeof path, "%s/%s/gain_computer_%s.bin", glue_resources(inst), CTL_GC_BUNDLE_DIR,
                      gains);
        if (!read_file(inst, path, "bundled ROM '", path, rom, &length)) return fmi2Error;
        std::memcpy(g.core.cpu.memory, rom, length);
        g.core.cpu.f = 2;
        g.core.cpu.sp = CTL_STACK_TOP;
        g.core.datasheet = 1;
        g.post_due = -1;
        g.active = 1;
        for (int i = 0; i < CTL_N_GAIN_VARIANTS; ++i)
            if (std::strcmp(gains, CTL_GAIN_VARIANTS[i]) == 0) g.posted_pc = CTL_GC_POSTED_PC[i];
        g.sample_t_states = std::llround(v[CTL_VR_SAMPLE_PERIOD].r * v[CTL_VR_CLOCK_FREQUENCY].r);
    }
    return fmi2OK;
}

// math.isclose(h, sample_period, rel_tol=1e-9, abs_tol=1e-12), as the pythonfmu FMU's check_step
bool is_close(double a, double b) {
    double tol = 1e-9 * std::fmax(std::fabs(a), std::fabs(b));
    return std::fabs(a - b) <= std::fmax(tol, 1e-12);
}

fmi2Status controller_do_step(glue_instance *inst, double t, double h) {
    controller_state &s = *static_cast<controller_state *>(glue_state(inst));
    glue_value *v = glue_values(inst);
    double period = v[CTL_VR_SAMPLE_PERIOD].r;
    if (!is_close(h, period)) {
        glue_log(inst, fmi2Error, "logStatusError", "fmi2DoStep at t = %g s: communication step %.17g s differs "
                 "from sample_period %.17g s; the firmware samples once per step and its rate weights assume "
                 "h = sample_period (set sample_period, or step by it)", t, h, period);
        return fmi2Error;
    }
    int words[CTL_N_ADC];
    for (int k = 0; k < CTL_N_ANALOG; ++k) words[k] = adc_word(v[CTL_ADC_VR[k]].r, CTL_ADC_LSB[k]);
    words[CTL_N_ANALOG] = index_word(v[CTL_VR_IW1].i);
    words[CTL_N_ANALOG + 1] = index_word(v[CTL_VR_IW2].i);

    // a refused pass leaves the machine as it was: keep a copy to put back
    controller_state &before = *static_cast<controller_state *>(glue_scratch(inst));
    std::memcpy(&before, &s, sizeof s);
    for (int k = 0; k < CTL_N_ADC; ++k) {
        s.in_ports[CTL_FIRST_ADC_PORT + 2 * k] = static_cast<uint8_t>(words[k] & 0xFF);
        s.in_ports[CTL_FIRST_ADC_PORT + 2 * k + 1] = static_cast<uint8_t>(words[k] >> 8);
    }
    int heading = heading_word(v[CTL_VR_HEADING].r), ordered = heading_word(v[CTL_VR_ORDERED_HEADING].r);
    s.in_ports[CTL_HEADING_PORT] = static_cast<uint8_t>(heading & 0xFF);
    s.in_ports[CTL_HEADING_PORT + 1] = static_cast<uint8_t>(heading >> 8);
    s.in_ports[CTL_ORDERED_HEADING_PORT] = static_cast<uint8_t>(ordered & 0xFF);
    s.in_ports[CTL_ORDERED_HEADING_PORT + 1] = static_cast<uint8_t>(ordered >> 8);
    s.in_ports[CTL_SWITCH_PORT] = static_cast<uint8_t>((v[CTL_VR_ERROR_LIMITER].i ? CTL_SWITCH_LIMITER : 0) |
                                                       (v[CTL_VR_HEADING_AUTOPILOT].i ? CTL_SWITCH_HEADING : 0) |
                                                       (v[CTL_VR_TRIM_CONTROL].i ? CTL_SWITCH_TRIM : 0));
    char why[256];
    uint32_t t_states = 0;
    bool ok = true;
    int64_t now = s.gc.samples * s.gc.sample_t_states;
    if (s.gc.active) {                      // the gain computer sees the same words, then the window
        ok = gc_sample(s.gc, now, words, why, sizeof why);
        if (ok) std::memcpy(&s.cpu.memory[CTL_GC_WINDOW], s.gc.window, CTL_GC_WINDOW_SIZE);
    }
    if (!ok) {
    } else if (!interrupt(s, CTL_SAMPLING_RST)) {
        std::snprintf(why, sizeof why, "the ROM did not accept the sampling interrupt (PC=0x%04x, interrupts "
                      "disabled)", s.cpu.pc);
        ok = false;
    } else {
        ok = run_to_halt(s, CTL_PASS_BUDGET, &t_states, why, sizeof why);
    }
    if (!ok) {
        std::memcpy(&s, &before, sizeof s);
        glue_log(inst, fmi2Error, "logStatusError", "fmi2DoStep at t = %g s: control pass failed: %s; the step "
                 "is refused and the machine restored", t, why);
        return fmi2Error;
    }
    unsigned stern = word_at(s.out_ports, CTL_STERN_PORT), bow = word_at(s.out_ports, CTL_BOW_PORT);
    v[CTL_VR_ADC_DEPTH].i = words[0];
    v[CTL_VR_ADC_PITCH].i = words[1];
    v[CTL_VR_ADC_SPEED].i = words[2];
    v[CTL_VR_DAC_STERN].i = static_cast<int>(stern);
    v[CTL_VR_DAC_BOW].i = static_cast<int>(bow);
    v[CTL_VR_STERN_PLANE_ORDER].r = (static_cast<double>(stern) - CTL_ZERO_WORD) * CTL_DAC_LSB;
    v[CTL_VR_BOW_PLANE_ORDER].r = (static_cast<double>(bow) - CTL_ZERO_WORD) * CTL_DAC_LSB;
    unsigned rudder = word_at(s.out_ports, CTL_RUDDER_PORT), trim = word_at(s.out_ports, CTL_TRIM_PUMP_PORT);
    unsigned ballast = word_at(s.out_ports, CTL_BALLAST_PUMP_PORT);
    v[CTL_VR_ADC_HEADING].i = heading;
    v[CTL_VR_DAC_RUDDER].i = static_cast<int>(rudder);
    v[CTL_VR_DAC_TRIM_PUMP].i = static_cast<int>(trim);
    v[CTL_VR_DAC_BALLAST_PUMP].i = static_cast<int>(ballast);
    v[CTL_VR_RUDDER_ORDER].r = (static_cast<double>(rudder) - CTL_ZERO_WORD) * CTL_RUDDER_LSB;
    v[CTL_VR_TRIM_PUMP_ORDER].r = (static_cast<double>(trim) - CTL_ZERO_WORD) * CTL_PUMP_LSB;
    v[CTL_VR_BALLAST_PUMP_ORDER].r = (static_cast<double>(ballast) - CTL_ZERO_WORD) * CTL_PUMP_LSB;
    v[CTL_VR_CLAMP_FLAGS].i = static_cast<int>(word_at(s.out_ports, CTL_FLAGS_PORT) & CTL_ALL_FLAGS);
    v[CTL_VR_TABLE_INDEX].i = s.out_ports[CTL_IU_PORT];
    v[CTL_VR_CYCLES].i = static_cast<int>(t_states);
    v[CTL_VR_COMPUTE_TIME].r = t_states / v[CTL_VR_CLOCK_FREQUENCY].r;
    v[CTL_VR_OVERRUN].i = v[CTL_VR_COMPUTE_TIME].r > h;
    if (s.gc.active) {
        gain_computer_state &g = s.gc;
        g.samples += 1;
        v[CTL_VR_GAIN_COMPUTER_BUSY].i = g.post_due > now;
        v[CTL_VR_GAIN_SOLUTIONS].i = static_cast<int>(g.solutions);
        v[CTL_VR_GAIN_SOLUTION_CYCLES].i = static_cast<int>(g.last_solution_t_states);
        if (g.solutions) {                  // the newest bank: SEQ's low bit
            const uint8_t *bank = &g.window[(g.window[CTL_GC_SEQ_OFFSET] & 1) ? CTL_GC_BANK_SIZE : 0];
            for (int k = 0; k < 8; ++k) v[CTL_VR_GAIN_STERN_1 + k].r = fp24_to_float(bank + 3 * k);
        }
    }
    return fmi2OK;
}

// the scratch buffer serves as the ROM buffer at initialisation and as the roll-back copy in a step
constexpr size_t SCRATCH = sizeof(controller_state) > CTL_ROM_MAX + 1 ? sizeof(controller_state) : CTL_ROM_MAX + 1;

}  // namespace

extern "C" const glue_model glue_model_definition = {
    CTL_MODEL_IDENTIFIER, CTL_GUID, CTL_N_VARIABLES, CTL_VARIABLES, sizeof(controller_state), SCRATCH,
    controller_initialize, controller_do_step, nullptr, nullptr,
};

// For controller_gains.cpp (the FMI 3.0 build's gain_table parameter): the 8080's memory and fp24 rounding.
extern "C" uint8_t *controller_memory(glue_instance *inst) {
    return static_cast<controller_state *>(glue_state(inst))->cpu.memory;
}

extern "C" void controller_fp24(double value, uint8_t out[3]) { fp24_from_float(value, out); }
