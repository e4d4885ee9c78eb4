"""The gain computer's Riccati solver: a program of fp24 operations, built from a vehicle file.

The second 8080 (controller_fmu/gain_computer.py, firmware gain_computer.asm) does not hold the algorithm
as hand-written loops but as a short interpreter and this generated list of operations on 3-byte cells in
its RAM; `run_program` here executes the same bytes on the fp24 model (controller_fmu/fp24.py), so the
8080 and this model can be compared bit for bit. docs/gains.md section 9 derives the numerics:

* **Speed-free coordinates.** With x^ = [z, w/u, theta, q/u] and the length s = u t the thesis model
  xdot = G x + B d has speed-free G^ = T^-1 G T / u and B^ = T^-1 B / u (T = diag(1, u, 1, u)); the cost
  becomes J / u, so K^ = u T K T solves an ARE in which speed appears only through the full model's
  hydrostatic column h / u^2. F = -K B = T^-1 F^ with F^ = -K^ B^.
* **Newton-Kleinman in correction form** from the previous solution K^: A = G^ - R^ K^, solve the
  Lyapunov equation A^T D + D A = -Res(K^), Res = K^ G^ + G^T K^ - K^ R^ K^ + Q, for the 10 unknowns of
  the symmetric D (Gaussian elimination with partial pivoting on a 10 x 11 system), K^ <- K^ + D; until
  D is below 2^-TOL_BITS of K^ entry by entry, at most MAX_STEPS; accepted only if K^ is positive definite
  (LDL^T pivots of a copy: NK from a start that does not stabilise can converge to another, indefinite,
  solution of the ARE); else once more from the reset K^, and a second failure rejects (REJECTED = 1).

Op format (7 bytes): opcode, then three little-endian words d, a, b (RAM addresses unless said otherwise).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

from controller_fmu import fp24
from controller_fmu.gain_table import Variant
from plant_fmu.vehicle import Vehicle
from fmu_common.units import FT


class Op(enum.IntEnum):
    END = 0      # stop the program
    ADD = 1      # (d) <- (a) + (b)
    SUB = 2      # (d) <- (a) - (b)
    MUL = 3      # (d) <- (a) * (b)
    DIV = 4      # (d) <- (a) / (b)            FDIV
    MADD = 5     # (d) <- (d) + (a) * (b)      two roundings
    MSUB = 6     # (d) <- (d) - (a) * (b)      two roundings
    MOV = 7      # (d) <- (a)
    NEG = 8      # (d) <- -(a)
    PIVOT = 9    # d = the pivot cell, a = rows (low byte) | bytes to swap (high byte), b = row stride
    SETB = 10    # byte (d) <- a
    DJNZ = 11    # byte (d) -= 1; if not 0 continue at program start + a
    JCONV = 12   # converged: every |correction| (NU cells from d, STRIDE apart) below 2^-TOL_BITS of its
                 # K cell (NU cells from a, 3 apart), judged on exponents; then continue at start + b
    JNPOS = 13   # (d) <= 0: continue at program start + b (the positive-definiteness test's pivots)


OP_SIZE = 7
N = 4                        # states
PAIRS = [(i, j) for i in range(N) for j in range(i, N)]   # the unknowns of a symmetric 4x4, row by row
NU = len(PAIRS)              # 10
STRIDE = 3 * (NU + 1)        # bytes per row of the 10 x 11 system
CELLS = 0x8100               # first cell in the gain computer's RAM
# Newton-Kleinman steps: until every correction is below 2^-TOL_BITS of its entry (exponent test:
# e(dK) + TOL_BITS < e(K) guarantees |dK| < 2^-TOL_BITS |K|), at most MAX_STEPS (docs/gains.md section 9).
TOL_BITS = 10
MAX_STEPS = 16
# Reset K^ is designed for this operating point: 10 kn, w1 = 1, w2 = 3000, c1 = c2 = 10.
RESET_POINT = (10 * 1.689, 1.0, 3000.0, 10.0, 10.0)
# The box of the law's inputs for the order error bound: the limiter's 4 ft and 10 deg, 5 ft/s, 3 deg/s.
ERROR_BOX_COUNTS = (48, 60, 2860, 3 * math.pi / 180 / 2 ** -14)
C_MIN_COUNTS = 8192

# The inputs the firmware writes before it starts the program (fp24 cells, in this order from CELLS).
INPUTS = ("speed_counts", "c1_counts", "c2_counts", "w1", "w2")


def _pair(i: int, j: int) -> int:
    return PAIRS.index((min(i, j), max(i, j)))


@dataclass(frozen=True)
class HatModel:
    """The speed-free coefficients of G^, B^ (thesis units, per ft of travel) and the hydrostatic column."""

    a: tuple[tuple[float, float], tuple[float, float]]    # G^ rows w, q over columns w, q
    b: tuple[tuple[float, float], tuple[float, float]]    # B^ rows w, q over columns ds, db
    h: tuple[float, float]                                # h / u^2 numerators (ft/s^2, 1/s^2 per rad)


def hat_model(vehicle: Vehicle) -> HatModel:
    """G^, B^ from the vehicle file in plain floats (the same bits on every machine: no LAPACK).

    The two-degree-of-freedom model of design/linear_model.py, whose rate terms are proportional to u and
    control terms to u^2, divided by them; the 2x2 mass matrix inverted by cofactors."""
    p = vehicle.prime
    l = vehicle.length / FT
    m, iy = vehicle.m_prime, vehicle.iy_prime
    m11, m12 = m - p("Zwdot"), -l * p("Zqdot")
    m21, m22 = -p("Mwdot") / l, iy - p("Mqdot")
    det = m11 * m22 - m12 * m21
    inv = ((m22 / det, -m12 / det), (-m21 / det, m11 / det))
    r = ((p("Zw") / l, m + p("Zq")), (p("Mw") / l ** 2, p("Mq") / l))
    d = ((p("Zds") / l, p("Zdb") / l), (p("Mds") / l ** 2, p("Mdb") / l ** 2))
    hydro = (0.0, vehicle.r_b[2] * vehicle.buoyancy / (0.5 * vehicle.rho * vehicle.length ** 5))

    def mul(x, y):
        return tuple(tuple(x[i][0] * y[0][j] + x[i][1] * y[1][j] for j in range(2)) for i in range(2))

    h = tuple(inv[i][0] * hydro[0] + inv[i][1] * hydro[1] for i in range(2))
    return HatModel(a=mul(inv, r), b=mul(inv, d), h=h)


def hat_matrices(hat: HatModel, u_a: float, variant: Variant) -> tuple[list[list[float]], list[list[float]]]:
    """G^ and B^ (4x4, 4x2 nested lists) at speed u_a ft/s."""
    g = [[0.0] * 4 for _ in range(4)]
    b = [[0.0] * 2 for _ in range(4)]
    g[0][1] = g[2][3] = 1.0
    for row, i in ((0, 1), (1, 3)):
        g[i][1], g[i][3] = hat.a[row]
        b[i][0], b[i][1] = hat.b[row]
    if variant is Variant.FULL:
        g[0][2] = -1.0
        g[1][2], g[3][2] = hat.h[0] / u_a ** 2, hat.h[1] / u_a ** 2
    return g, b


def initial_k_hat(hat: HatModel, variant: Variant, u_a: float, w1: float, w2: float, c1: float, c2: float,
                  step: float = 2.0, length: float = 400.0) -> list[list[float]]:
    """The reset value of K^: the thesis's backward integration of eq. (12) in speed-free form (RK4 in
    `step` ft over `length` ft of travel from K^ = 0), plain floats in a fixed order, so the ROM is the same
    on every machine. It need not be steady, only stabilising: the Newton-Kleinman steps polish it."""
    g, b = hat_matrices(hat, u_a, variant)
    q = [[0.0] * 4 for _ in range(4)]
    q[0][0], q[2][2] = w1, w2
    r = [[sum(b[i][k] * b[j][k] / (c1, c2)[k] for k in range(2)) for j in range(4)] for i in range(4)]

    def mm(x, y):
        return [[sum(x[i][k] * y[k][j] for k in range(4)) for j in range(4)] for i in range(4)]

    def rhs(k):
        kg = mm(k, g)
        krk = mm(mm(k, r), k)
        return [[kg[i][j] + kg[j][i] - krk[i][j] + q[i][j] for j in range(4)] for i in range(4)]

    def axpy(k, s, d):
        return [[k[i][j] + s * d[i][j] for j in range(4)] for i in range(4)]

    k = [[0.0] * 4 for _ in range(4)]
    for _ in range(round(length / step)):
        k1 = rhs(k)
        k2 = rhs(axpy(k, step / 2, k1))
        k3 = rhs(axpy(k, step / 2, k2))
        k4 = rhs(axpy(k, step, k3))
        k = [[k[i][j] + step / 6 * (k1[i][j] + 2 * k2[i][j] + 2 * k3[i][j] + k4[i][j]) for j in range(4)]
             for i in range(4)]
        k = [[0.5 * (k[i][j] + k[j][i]) for j in range(4)] for i in range(4)]
    return k


# ------------------------------------------------------------------------------------ the program builder

@dataclass
class _Builder:
    code: bytearray = field(default_factory=bytearray)
    next_cell: int = CELLS
    cells: dict[str, int] = field(default_factory=dict)
    init: dict[int, bytes] = field(default_factory=dict)      # cell -> its reset value

    def cell(self, name: str, value: float | None = None) -> int:
        addr = self.next_cell
        self.next_cell += 3
        self.cells[name] = addr
        if value is not None:
            self.init[addr] = fp24.from_float(value)
        return addr

    def op(self, code: Op, d: int, a: int = 0, b: int = 0) -> None:
        self.code += bytes([code]) + d.to_bytes(2, "little") + a.to_bytes(2, "little") + b.to_bytes(2, "little")

    def combine(self, dst: int, terms) -> int:
        """dst <- sum of sign * x * y over `terms` (sign +1/-1; x, y a cell, 0 or 1); structural zeros and
        ones are folded away. Returns 0 if every term is zero, else dst."""
        terms = [(s, x, y) for s, x, y in terms if x != 0 and y != 0]
        terms = [(s, y, 1) if x == 1 else (s, x, y) for s, x, y in terms]
        terms = [(s, self.cells["one"], 1) if x == 1 else (s, x, y) for s, x, y in terms]
        if not terms:
            return 0
        first, *rest = terms
        s, x, y = first
        if y == 1:
            self.op(Op.MOV if s > 0 else Op.NEG, dst, x)
        else:
            self.op(Op.MUL, dst, x, y)
            if s < 0:
                self.op(Op.NEG, dst, dst)
        for s, x, y in rest:
            if y == 1:
                self.op(Op.ADD if s > 0 else Op.SUB, dst, dst, x)
            else:
                self.op(Op.MADD if s > 0 else Op.MSUB, dst, x, y)
        return dst

    def store(self, dst: int, value: int) -> None:
        """dst <- a symbol (0 writes the zero cell)."""
        if value == 0:
            self.op(Op.MOV, dst, self.cells["zero"])
        elif value == 1:
            self.op(Op.MOV, dst, self.cells["one"])
        elif value != dst:
            self.op(Op.MOV, dst, value)


@dataclass(frozen=True)
class GainProgram:
    """What the gain computer's ROM holds besides its code: the program and the reset image of its cells."""

    code: bytes                  # the op list
    init_start: int              # RAM address of the first initialised cell
    init: bytes                  # the cells' reset image, copied from ROM to RAM at reset
    cells: dict[str, int]        # name -> RAM address
    variant: Variant
    iterations: int              # at most this many Newton-Kleinman steps

    @property
    def inputs(self) -> int:
        return self.cells[INPUTS[0]]

    @property
    def post(self) -> int:
        """RAM address of the 8 posted gains, in the control ROM's row order G(1,1)..G(4,1), G(1,2)..G(4,2)."""
        return self.cells["post0"]

    def k_hat(self) -> list[int]:
        """RAM addresses of K^'s 10 unknowns, in the order of PAIRS."""
        return [self.cells[f"k{i}{j}"] for i, j in PAIRS]


def build_program(hat: HatModel, variant: Variant, rom_scales: tuple[float, float, float, float],
                  speed_lsb_ftps: float, k_start: list[list[float]], iterations: int = MAX_STEPS
                  ) -> GainProgram:
    """The op list and cell image for one vehicle and variant. `rom_scales[I]`: the control ROM's scale of
    row I (G = F * scale, build/roms.py); `speed_lsb_ftps`: ft/s per speed count; `k_start`: K^ at reset."""
    variant = Variant.parse(variant)
    bld = _Builder()
    for name in INPUTS:
        bld.cell(name)
    one, zero = bld.cell("one", 1.0), bld.cell("zero", 0.0)
    del one, zero
    spl = bld.cell("speed_lsb", speed_lsb_ftps)
    inv_w = bld.cell("weight_counts", 1024.0)
    b = [[0, 0] for _ in range(N)]
    g = [[0] * N for _ in range(N)]
    g[0][1] = g[2][3] = 1
    for row, i in ((0, 1), (1, 3)):
        for j, col in ((0, 1), (1, 3)):
            g[i][col] = bld.cell(f"g{i}{col}", hat.a[row][j])
        for j in range(2):
            b[i][j] = bld.cell(f"b{i}{j}", hat.b[row][j])
    if variant is Variant.FULL:
        g[0][2] = bld.cell("minus_one", -1.0)
        h = [bld.cell("h1", hat.h[0]), bld.cell("h3", hat.h[1])]
    # -B^ * scale_I of the posted gains (below), one constant per product
    nbs = {(k, j, i): bld.cell(f"nbs{k}{j}{i}", -hat.b[k // 2][j] * rom_scales[i])
           for k in (1, 3) for j in range(2) for i in range(N)}
    kreset = [bld.cell(f"kreset{i}{j}", k_start[i][j]) for i, j in PAIRS]  # K^ at reset, for a restart
    kcell = [bld.cell(f"k{i}{j}", k_start[i][j]) for i, j in PAIRS]   # K^, kept between solutions
    kx = [[kcell[_pair(i, j)] for j in range(N)] for i in range(N)]      # K^ as a symmetric view
    lsys = bld.cell("L")                          # the 10 x 11 system of the Newton step
    bld.next_cell = lsys + STRIDE * NU
    init_end = lsys
    lcell = [[lsys + STRIDE * p + 3 * q for q in range(NU + 1)] for p in range(NU)]

    c = bld.cells
    u = bld.cell("u")
    bld.op(Op.MUL, u, c["speed_counts"], spl)
    ic = [bld.cell("inv_c1"), bld.cell("inv_c2")]
    bld.op(Op.DIV, ic[0], inv_w, c["c1_counts"])
    bld.op(Op.DIV, ic[1], inv_w, c["c2_counts"])
    if variant is Variant.FULL:
        uu = bld.cell("u2")
        bld.op(Op.MUL, uu, u, u)
        for i, hc in ((1, h[0]), (3, h[1])):
            g[i][2] = bld.cell(f"g{i}2")
            bld.op(Op.DIV, g[i][2], hc, uu)
    # R^ = B^ S^-1 B^T: rows and columns 1 and 3 only
    r = [[0] * N for _ in range(N)]
    for i in (1, 3):
        t = [bld.cell(f"bs{i}{j}") for j in range(2)]
        for j in range(2):
            bld.op(Op.MUL, t[j], b[i][j], ic[j])
        for k in (1, 3):
            if k >= i:
                r[i][k] = r[k][i] = bld.combine(bld.cell(f"r{i}{k}"), [(1, t[0], b[k][0]), (1, t[1], b[k][1])])
    qm = [[0] * N for _ in range(N)]
    qm[0][0], qm[2][2] = c["w1"], c["w2"]

    counter, retry, always = bld.cell("counter"), bld.cell("retry"), bld.cell("always")
    bld.cell("rejected")                          # byte: 1 if the last solution was rejected (not posted)
    bld.op(Op.SETB, retry, 2)
    bld.op(Op.SETB, counter, iterations)
    loop = len(bld.code)
    rk = [[bld.combine(bld.cell(f"rk{i}{j}"), [(1, r[i][k], kx[k][j]) for k in range(N)]) for j in range(N)]
          for i in range(N)]
    a = [[bld.combine(bld.cell(f"a{i}{j}"), [(1, g[i][j], 1), (-1, rk[i][j], 1)])
          if rk[i][j] else g[i][j] for j in range(N)] for i in range(N)]
    # right-hand side -Res(K^), Res = K^ G^ + G^T K^ - K^ R^ K^ + Q (the Newton step in correction form)
    for p, (i, j) in enumerate(PAIRS):
        terms = [(-1, kx[i][k], g[k][j]) for k in range(N)] + [(-1, kx[j][k], g[k][i]) for k in range(N)]
        terms += [(1, kx[i][k], rk[k][j]) for k in range(N)] + [(-1, qm[i][j], 1)]
        bld.store(lcell[p][NU], bld.combine(lcell[p][NU], terms))
    for p, (i, j) in enumerate(PAIRS):            # row (i, j) of A^T X + X A
        coef: dict[int, list] = {q: [] for q in range(NU)}
        for k in range(N):
            coef[_pair(k, j)].append((1, a[k][i], 1))
            coef[_pair(i, k)].append((1, a[k][j], 1))
        for q in range(NU):
            bld.store(lcell[p][q], bld.combine(lcell[p][q], coef[q]))
    for k in range(NU):                           # elimination with partial pivoting
        bld.op(Op.PIVOT, lcell[k][k], (NU - k) | (3 * (NU + 1 - k)) << 8, STRIDE)
        for i in range(k + 1, NU):
            bld.op(Op.DIV, lcell[i][k], lcell[i][k], lcell[k][k])
            for j in range(k + 1, NU + 1):
                bld.op(Op.MSUB, lcell[i][j], lcell[i][k], lcell[k][j])
    for i in reversed(range(NU)):                 # back substitution into the right-hand column
        for j in range(i + 1, NU):
            bld.op(Op.MSUB, lcell[i][NU], lcell[i][j], lcell[j][NU])
        bld.op(Op.DIV, lcell[i][NU], lcell[i][NU], lcell[i][i])
    for p in range(NU):
        bld.op(Op.ADD, kcell[p], kcell[p], lcell[p][NU])
    jconv = len(bld.code)
    bld.op(Op.JCONV, lcell[0][NU], kcell[0], 0)
    bld.op(Op.DJNZ, counter, loop)
    # not converged in `iterations` steps: once more from reset; after the second time judge what there is
    # (near 1 kn the full model's fp24 floor lies at the 2^-TOL_BITS threshold: right, but not "converged")
    bld.op(Op.DJNZ, retry, 0)
    no_conv_restart = len(bld.code) - OP_SIZE
    bld.op(Op.SETB, retry, 1)                     # so that a failed acceptance below rejects, not restarts
    bld.code[jconv + 5:jconv + 7] = len(bld.code).to_bytes(2, "little")
    # acceptance: K^ positive definite (LDL^T of a copy, every pivot > 0; Sylvester). A Newton-Kleinman
    # fixed point solves the ARE, and its only positive semidefinite solution is the stabilising one, so a
    # wrong fixed point (from a warm start that does not stabilise the new operating point: seen in the
    # full model after speed changes, an indefinite K^ with a positive diagonal) cannot pass.
    m = [[bld.cell(f"pd{i}{j}") if j <= i else 0 for j in range(N)] for i in range(N)]
    pdt = bld.cell("pdt")
    for p, (i, j) in enumerate(PAIRS):
        bld.op(Op.MOV, m[j][i], kcell[p])
    pd_jumps = []
    for k in range(N):
        pd_jumps.append(len(bld.code))
        bld.op(Op.JNPOS, m[k][k], 0, 0)
        for i in range(k + 1, N):
            bld.op(Op.DIV, pdt, m[i][k], m[k][k])
            for j in range(k + 1, i + 1):
                bld.op(Op.MSUB, m[i][j], pdt, m[j][k])
    bld.op(Op.SETB, c["rejected"], 0)
    bld.op(Op.SETB, always, 2)
    jump_post = len(bld.code)
    bld.op(Op.DJNZ, always, 0)
    # not positive definite: once more from reset (first time), else reject: K^ back to reset and the post
    # cells left as they are (the firmware posts the previous set again; REJECTED says so)
    pd_fail = len(bld.code)
    for at in pd_jumps:
        bld.code[at + 5:at + 7] = pd_fail.to_bytes(2, "little")
    bld.op(Op.DJNZ, retry, 0)
    pd_fail_restart = pd_fail
    bld.op(Op.SETB, c["rejected"], 1)
    for p in range(NU):
        bld.op(Op.MOV, kcell[p], kreset[p])
    bld.op(Op.END, 0)
    bld.code[jump_post + 3:jump_post + 5] = len(bld.code).to_bytes(2, "little")
    # posted G(I,J) = F(I,J) * scale_I, F^ = -K^ B^ (F = F^ / u in rows w, q), in the measured-rate form
    # (full: the pitch row plus the w row, u F(2,.) = F^(2,.))
    post = [bld.cell(f"post{n}") for n in range(8)]
    for j in range(2):
        for i in range(N):
            rows = (i, 1) if variant is Variant.FULL and i == 2 else (i,)
            dst = bld.combine(post[4 * j + i], [(1, kx[r][k], nbs[k, j, i]) for r in rows for k in (1, 3)])
            if i in (1, 3):
                bld.op(Op.DIV, dst, dst, u)
    bld.op(Op.END, 0)
    restart = len(bld.code)
    for at in (no_conv_restart, pd_fail_restart):
        bld.code[at + 3:at + 5] = restart.to_bytes(2, "little")
    for p in range(NU):
        bld.op(Op.MOV, kcell[p], kreset[p])
    bld.op(Op.SETB, counter, iterations)
    bld.op(Op.SETB, always, 2)
    bld.op(Op.DJNZ, always, loop)
    init = bytearray()
    for addr in range(CELLS + 3 * len(INPUTS), init_end, 3):
        init += bld.init.get(addr, fp24.ZERO)
    return GainProgram(code=bytes(bld.code), init_start=CELLS + 3 * len(INPUTS), init=bytes(init),
                       cells=dict(bld.cells), variant=variant, iterations=iterations)


# ---------------------------------------------------------------------------- the model of the interpreter

_ARITH = {Op.ADD: fp24.fadd, Op.SUB: fp24.fsub, Op.MUL: fp24.fmul, Op.DIV: fp24.fdiv}


def run_program(program: GainProgram, memory: bytearray) -> None:
    """Execute the op list on `memory` (64 KiB, the gain computer's address space) with the fp24 model."""
    code, pc = program.code, 0

    def get(addr):
        return bytes(memory[addr:addr + 3])

    while True:
        op = Op(code[pc])
        d, a, b = (int.from_bytes(code[pc + k:pc + k + 2], "little") for k in (1, 3, 5))
        pc += OP_SIZE
        if op is Op.END:
            return
        if op in _ARITH:
            memory[d:d + 3] = _ARITH[op](get(a), get(b))
        elif op is Op.MADD:
            memory[d:d + 3] = fp24.fadd(get(d), fp24.fmul(get(a), get(b)))
        elif op is Op.MSUB:
            memory[d:d + 3] = fp24.fsub(get(d), fp24.fmul(get(a), get(b)))
        elif op is Op.MOV:
            memory[d:d + 3] = get(a)
        elif op is Op.NEG:
            memory[d:d + 3] = fp24.fneg(get(a))
        elif op is Op.PIVOT:
            rows, nbytes = a & 0xFF, a >> 8
            best = max(range(rows), key=lambda r: (fp24.magnitude_key(get(d + r * b)), -r))
            if best:
                o = d + best * b
                memory[d:d + nbytes], memory[o:o + nbytes] = memory[o:o + nbytes], memory[d:d + nbytes]
        elif op is Op.SETB:
            memory[d] = a & 0xFF
        elif op is Op.DJNZ:
            memory[d] = (memory[d] - 1) & 0xFF
            if memory[d]:
                pc = a
        elif op is Op.JNPOS:
            if fp24.fsgn(get(d)) <= 0:
                pc = b
        elif op is Op.JCONV:
            if all((memory[d + STRIDE * p + 2] & 0x7F) + TOL_BITS < (memory[a + 3 * p + 2] & 0x7F)
                   for p in range(NU)):
                pc = b


def fresh_memory(program: GainProgram) -> bytearray:
    """The gain computer's RAM after reset: the cell image in place."""
    memory = bytearray(0x10000)
    memory[program.init_start:program.init_start + len(program.init)] = program.init
    return memory


def to_float_list(memory, addresses) -> list[float]:
    return [fp24.to_float(bytes(memory[a:a + 3])) for a in addresses]


def order_error_bound(gains, reference) -> tuple[float, float]:
    """The largest plane-order error (rad; stern, bow) that gains (8 posted values, D/A counts times c
    counts per A/D count) can cause against `reference` for inputs inside ERROR_BOX_COUNTS and c >= 8:
    DAC_LSB * sum_I |dG(I,J)| * Ymax_I / C_min, every input at the corner that adds up."""
    from controller_fmu.channels import DAC_LSB
    return tuple(DAC_LSB * sum(abs(gains[4 * j + i] - reference[4 * j + i]) * ERROR_BOX_COUNTS[i]
                               for i in range(N)) / C_MIN_COUNTS for j in range(2))
