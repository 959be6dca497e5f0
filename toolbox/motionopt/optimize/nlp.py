"""Transcription of a MotionProblem into an NLP for IPOPT (casadi.nlpsol).

Points in normalised time s (integration, constraint and instant points, shared where they coincide)
are grouped by what is evaluated at them; each group maps one per-point function over its points.
The per-point input z is linear in the decision vector x (z = A x + b), so the Lagrangian Hessian is
sum_k A_k^T H_k A_k with a small per-point H_k, which we build ourselves:
with the per-point Lagrangian Phi(z, y(z)) and y = dyn(z) the dynamics outputs (torques, support
wrench): H_k = Jy^T Phi_yy Jy + Jy^T Phi_yz + Phi_zy Jy + Phi_zz (+ Hess(mu . y) with mu = dPhi/dy)
- 'exact': all terms; the dynamics' curvature Hess(mu . y) is one compiled function of (z, mu),
- 'gauss-newton': without Hess(mu . y) (cheap: Jy is what the constraint Jacobian needs anyway),
- 'limited-memory': IPOPT's quasi-Newton approximation.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ..core.cache import content_hash, verify_cached
from ..problem.build import MotionProblem
from .compiled import OPTIMIZED, Build, LibraryBuilder, choose, compile_mode, generate
from .compiled import load as load_external
from .hessians import HESSIANS
from ..problem.point import PointSymbols
from ..problem.terms import Block

_KEY = 1e-9
# The curvature's optimized build: casadi's avoid_stack (work values in the work array): measured
# 2.3x faster per call than with local variables at -O1 on Talos (docs/performance.md, "Cold start")
CURVATURE_BUILD = Build("-O1", stack=True)


@dataclass
class Group:
    """Points sharing one per-point function. `rows` lists (block, offset, size) within g_k.

    `extra`: sorted names of the per-point blocks evaluated here only because these are refinement
    points of theirs (empty at constraint points, where every per-point block holds).
    `separate`: a group of one `Block.separate` block (kinematic rows in Functions of their own, so
    changing that block recompiles only them); its functions never evaluate the dynamics."""

    s: np.ndarray
    w: np.ndarray
    con: bool
    instant: float | None
    blocks: list
    endpoints: list
    extra: tuple = ()
    separate: bool = False
    n_g: int = 0
    rows: list = field(default_factory=list)

    @property
    def signature(self) -> tuple:
        """What is evaluated at the group's points: the key of its per-point Functions (a
        block's `key` tells apart two contents of a block of the same name)."""
        keys = tuple(b.key for b in self.blocks if b.key)
        if self.separate:
            return ("separate", self.blocks[0].name, keys)
        return (self.con, self.instant, self.extra) + ((keys,) if keys else ())

    @property
    def n_params(self) -> int:
        """Per-point constants of the group's blocks (`Block.params`), after (c_r, friction)."""
        return sum(b.n_params for b in self.blocks)

    @property
    def n_aux(self) -> int:
        """Per-point decision variables of the group's own (separate blocks only)."""
        return sum(b.n_aux for b in self.blocks) if self.separate else 0

    def params(self) -> np.ndarray:
        """(n_params, N) the blocks' per-point constants at the group's points."""
        cols = [np.concatenate([np.asarray(b.params(float(s)), float).ravel()
                                for b in self.blocks if b.n_params] or [np.zeros(0)]) for s in self.s]
        return np.array(cols, float).T.reshape(self.n_params, len(self.s))


def _sparse_sum(rows, cols, vals, shape) -> ca.DM:
    """Sparse DM from triplets, duplicates summed (tied coefficients add their basis values)."""
    from scipy.sparse import coo_matrix

    m = coo_matrix((np.asarray(vals, float), (np.asarray(rows, int), np.asarray(cols, int))),
                   shape=shape).tocsc()
    m.sum_duplicates()
    m.eliminate_zeros()
    sp = ca.Sparsity(shape[0], shape[1], m.indptr.tolist(), m.indices.tolist())
    return ca.DM(sp, m.data.tolist())


def _sparse_dm(M: np.ndarray) -> ca.DM:
    """DM with the structural zeros of M dropped: a dense DM of a 0/1 map would make every
    row built from it depend on every variable (dense Jacobian rows, dense KKT fill)."""
    r, c = np.nonzero(M)
    return _sparse_sum(r, c, M[r, c], M.shape)


def trapezoid_weights(n: int) -> np.ndarray:
    w = np.full(n, 1.0 / (n - 1))
    w[0] = w[-1] = 0.5 / (n - 1)
    return w


def _point_key(s) -> float:
    """Points closer than 1e-9 in s are one point."""
    return round(float(s) / _KEY) * _KEY


def make_groups(problem: MotionProblem, s_int: np.ndarray, s_con: np.ndarray,
                extra_points: dict | None = None) -> list[Group]:
    """Groups of the points of the integration grid, the constraint grid, the `at:` instants and
    the refinement points. Per-point blocks (`at` None) hold at every constraint point; a block
    named in `extra_points` (block name -> s values) also holds at its own points, without the
    other blocks. A group's signature is (constraint point, instant, extra block names)."""
    terms = problem.terms
    instants = sorted({a for b in terms.blocks if b.at for a in b.at} | {e.s for e in terms.endpoints})
    w_int = trapezoid_weights(len(s_int))
    points: dict[float, dict] = {}
    key = _point_key

    def point(s):
        return points.setdefault(key(s), {"s": float(s), "w": 0.0, "con": False, "inst": None,
                                          "extra": set()})

    for s, w in zip(s_int, w_int):
        point(s)["w"] += w
    for s in s_con:
        point(s)["con"] = True
    for s in instants:
        point(s)["inst"] = float(s)
    per_point = [b.name for b in terms.blocks if b.at is None]
    extra_points = dict(extra_points or {})
    for b in terms.blocks:  # a block's own fixed grid (`Block.points`), beside refinement points
        if b.points and b.at is None:
            extra_points[b.name] = np.union1d(np.asarray(extra_points.get(b.name, []), float), b.points)
    for name, pts in extra_points.items():
        if name not in per_point:
            raise ValueError(f"refinement points for '{name}': not a constraint term evaluated at "
                             f"every constraint point (those are: {', '.join(per_point) or 'none'})")
        pts = np.atleast_1d(np.asarray(pts, float))
        if pts.size and (pts.min() < -_KEY or pts.max() > 1.0 + _KEY):
            raise ValueError(f"refinement points for '{name}' outside [0, 1]")
        for s in pts:
            point(min(max(float(s), 0.0), 1.0))["extra"].add(name)
    separate = {b.name: b for b in terms.blocks if b.separate}
    by_sig: dict = {}
    own: dict = {name: [] for name in separate}  # separate block -> its points
    for p in sorted(points.values(), key=lambda p: p["s"]):
        for name in separate:
            if p["con"] or name in p["extra"]:
                own[name].append(p["s"])
        extra = () if p["con"] else tuple(sorted(set(p["extra"]) - set(separate)))
        if not (p["con"] or extra or p["inst"] is not None or p["w"]):
            continue  # a refinement point of separate blocks only
        sig = (p["con"], None if p["inst"] is None else key(p["inst"]), extra)
        by_sig.setdefault(sig, []).append(p)
    groups = []
    for (con, inst, extra), pts in by_sig.items():
        blocks = [b for b in terms.blocks if not b.separate and (
                  (b.at is None and (con or b.name in extra))
                  or (inst is not None and b.at and any(abs(a - inst) < _KEY for a in b.at)))]
        endpoints = [e for e in terms.endpoints if inst is not None and abs(e.s - inst) < _KEY]
        groups.append(_with_rows(Group(s=np.array([p["s"] for p in pts]),
                                       w=np.array([p["w"] for p in pts]), con=con, instant=inst,
                                       blocks=blocks, endpoints=endpoints, extra=extra)))
    for name, pts in own.items():
        if pts:
            groups.append(_with_rows(Group(s=np.array(pts), w=np.zeros(len(pts)), con=False,
                                           instant=None, blocks=[separate[name]], endpoints=[],
                                           separate=True)))
    return groups


def _with_rows(g: Group) -> Group:
    off = 0
    for b in g.blocks:
        g.rows.append((b, off, len(b.lb)))
        off += len(b.lb)
    g.n_g = off
    return g


def _point_outputs(problem: MotionProblem, pt: PointSymbols, group: Group, w, pp, aux=None):
    """(objective contribution, constraint rows) at one point, as SX; `pp`: the group's per-point
    constants (each block with `n_params` reads its slice); `aux`: a separate block's own
    per-point variables (`Block.n_aux`)."""
    terms = problem.terms
    obj = ca.SX(0)
    if not group.separate:
        f_t = sum((it.weight * it.expr(pt) for it in terms.integrands if it.per_time), ca.SX(0))
        f_s = sum((it.weight * it.expr(pt) for it in terms.integrands if not it.per_time), ca.SX(0))
        obj = w * (pt.T * f_t + f_s)
    for e in group.endpoints:
        obj = obj + e.weight * e.expr(pt)
    rows, off = [], 0
    for b in group.blocks:
        if b.n_aux:
            rows.append(ca.vec(b.expr(pt, pp[off:off + b.n_params], aux)))
            off += b.n_params
        elif b.n_params:
            rows.append(ca.vec(b.expr(pt, pp[off:off + b.n_params])))
            off += b.n_params
        else:
            rows.append(ca.vec(b.expr(pt)))
    g = ca.vertcat(*rows) if rows else ca.SX(0, 1)
    return obj, g


def _code_key(*methods) -> str:
    """Hash of the source of the methods that build a large per-point Function: with the C source
    of the dynamics it keys the libraries of the dynamics' Jacobian, curvature and local assembly,
    so a warm run loads them without building their symbolic graphs (and an edit of that code
    builds new ones)."""
    import inspect

    return content_hash(*(inspect.getsource(m) for m in methods))


def _sparsity_text(sp: ca.Sparsity) -> str:
    return f"{sp.size1()}x{sp.size2()}:{list(sp.colind())}:{list(sp.row())}"


def _tag(group: Group) -> str:
    """Stable Function name part of a group signature."""
    if group.separate:  # term names need not be C names: a digest of the signature
        return "sep_" + content_hash(*map(str, group.signature), length=10)
    at = "" if group.instant is None else "_at_" + f"{group.instant:.9f}".rstrip("0").rstrip(".").replace(".", "_")
    # refinement points of some blocks: a digest of their names (term names need not be C names)
    ref = "_ref_" + content_hash(*group.extra, length=10) if group.extra else ""
    keys = group.signature[3:]
    blocks = "_k_" + content_hash(*map(str, keys), length=10) if keys else ""
    return ("con" if group.con else "int") + at + ref + blocks


class Transcription:
    """The NLP of one problem on given constraint points; rebuilt cheaply when points are added
    (per-point functions are cached in `cache` by signature and compiled once per content).

    s_con: the constraint grid, where every per-point block holds. extra_points: optional
    refinement points per block (block name -> s values): that block only also holds there
    (points already on s_con are dropped; what is left is `self.extra_points`).

    Per point k, z_k = A_k x + b_k only involves the degree+1 spline coefficients whose basis
    functions are non-zero at s_k ("local" coefficients: degree+1 per joint and per wrench
    component, plus T). Per-point derivative functions take the basis values as an input and return
    derivatives with respect to the local coefficients; they are summed into x-space by constant 0/1
    scatter matrices, after summing the points that share the same local coefficients.

    hessian: 'exact', 'gauss-newton' (no dynamics curvature), 'exact-constraints' (the curvature at
    points that carry constraints only), 'limited-memory' (no Hessian Functions: IPOPT's
    quasi-Newton approximation). threads: evaluations of per-point functions run in that
    many threads (casadi thread map), and missing libraries compile that many at a time.
    progress: a stream for the compile's progress lines (`compiled.LibraryBuilder`)."""

    def __init__(self, problem: MotionProblem, s_con: np.ndarray, *, hessian: str = "gauss-newton",
                 compile: bool = False, n_int: int | None = None, cache: dict | None = None,
                 threads: int = 1, extra_points: dict | None = None, progress=None):
        if hessian not in HESSIANS:
            raise ValueError(f"unknown Hessian mode '{hessian}' (known: {', '.join(HESSIANS)})")
        disc = problem.config["discretization"]
        self.problem = problem
        self.hessian = hessian
        self.compile = bool(compile)
        self.threads = max(1, int(threads))
        self.progress = progress
        self.s_int = np.linspace(0.0, 1.0, int(n_int or disc["integration_points"]))
        self.s_con = np.unique(np.asarray(s_con, float))
        on_grid = {_point_key(s) for s in self.s_con}
        self.extra_points = {}
        for name, pts in (extra_points or {}).items():
            pts = np.unique(np.atleast_1d(np.asarray(pts, float)))
            self.extra_points[name] = np.array([s for s in pts if _point_key(s) not in on_grid])
        self.groups = make_groups(problem, self.s_int, self.s_con, self.extra_points)
        self.extra_points = {k: v for k, v in self.extra_points.items() if v.size}
        self.cache = cache if cache is not None else {}
        self._params: dict = {}  # id(group) -> its blocks' per-point constants (DM)
        self.layout = problem.layout
        self.timing = {"symbolic": 0.0, "compile": 0.0, "libraries_built": 0}
        self._functions()
        self._build()

    # ---- per-point functions -------------------------------------------------------------------
    def _key(self, *parts):
        return ("compiled" if self.compile else "sx",) + parts

    def _curvature_needed(self) -> bool:
        return self.hessian in ("exact", "exact-constraints")

    def _functions(self):
        """Build (and compile, when asked) every per-point Function this transcription needs.

        Missing libraries compile while the following ones are built (`LibraryBuilder`): the
        dynamics' derivatives and the local assembly first (the largest), then the groups.
        timing["compile"] is the time spent waiting for the compiler after the symbolic build."""
        t0 = time.perf_counter()
        self.mode = compile_mode() if self.compile else None
        todo = LibraryBuilder(workers=self.threads, progress=self.progress, label={
            "tiered": "a quick -O0 build now, the optimized one later in the background",
            "optimized": "the optimized build", "quick": "a quick -O0 build"}.get(self.mode, ""))
        loads = []
        self._queued = 0
        new = [g for g in self.groups if self._key("group", *g.signature) not in self.cache]
        if new and self.progress is not None:
            from ..core.phases import announce

            n_pts = sum(len(g.s) for g in new)
            announce(self.progress, "build", f"the NLP's per-point functions: {len(new)} group"
                     f"{'s' if len(new) != 1 else ''} of points ({n_pts} points), {self.hessian} Hessian"
                     + (", dynamics derivatives" if self._key("dyn") not in self.cache else ""))
        try:
            self._dyn_functions(todo, loads)
            if self.hessian != "limited-memory":
                self._local_function(todo, loads)
            for grp in self.groups:
                self._group_functions(grp, todo, loads)
        except BaseException:
            todo.cancel()
            raise
        sym = time.perf_counter() - t0
        if todo:
            t1 = time.perf_counter()
            built = todo.wait()
            self.timing["compile"] += time.perf_counter() - t1
            self.timing["libraries_built"] += len(built)
            self.timing.setdefault("libraries", {}).update(built)
        elif loads and self.progress is not None:
            from ..core.phases import announce

            announce(self.progress, "compile", f"none needed: {len(loads)} librar"
                     f"{'y' if len(loads) == 1 else 'ies'} of generated C already built (once per "
                     f"machine, cached in {loads[0][2].parent})")
        # optimized builds queued for the background (started by the caller when its run ends:
        # `background_build.start`; during the run it would share the cores with the solve)
        self.timing["optimized_queued"] = self.timing.get("optimized_queued", 0) + self._queued
        for key, names, path in loads:
            self.cache[key] = {n: load_external(n, path) for n in names}
        self.timing["symbolic"] += sym
        if self.hessian != "limited-memory":
            self._local_composition()
        self.cache["dyn"] = self._fn("dyn")["mo_dyn"]
        self._check_sparsities()

    def _check_sparsities(self):
        """The Jacobian and curvature Functions (built or loaded) have the sparsity the local
        assembly was generated for (a mismatch would silently drop entries)."""
        if self.hessian == "limited-memory":
            return
        dyn, _ = self._dyn_sx()
        local = self._fn("local", self._curvature_needed())
        local = next(iter(local.values()))
        jac = self._fn("dyn")["jac_mo_dyn"]
        if jac.sparsity_out(0) != local.sparsity_in(0) or jac.sparsity_out(0) != dyn.sparsity_jac(0, 0):
            raise RuntimeError("dynamics Jacobian sparsity differs from the one the assembly expects")
        if self._curvature_needed():
            curv = self._fn("curv")["mo_dyn_curv"]
            if curv.sparsity_out(0) != local.sparsity_in(4):
                raise RuntimeError("dynamics curvature sparsity differs from the one the assembly expects")

    def _fn(self, *parts):
        return self.cache[self._key(*parts)]

    def _point_symbols(self, split: bool) -> PointSymbols:
        key = ("point_symbols", split)
        if key not in self.cache:
            self.cache[key] = PointSymbols(self.problem.setup, split_dynamics=split)
        return self.cache[key]

    def _dyn_sx(self):
        """mo_dyn (z) -> (y) and its C source (cheap: the key of its derivatives' libraries)."""
        if "dyn_sx" not in self.cache:
            pt = self._point_symbols(False)
            f = ca.Function("mo_dyn", [pt.z], [pt.y_expr], ["z"], ["y"], {"cse": True})
            self.cache["dyn_sx"] = (f, generate([f]))
        return self.cache["dyn_sx"]

    def _dyn_functions(self, todo, loads):
        """mo_dyn, jac_mo_dyn (z, out_y) -> Jy (casadi's Jacobian convention, so MX AD through the
        compiled mo_dyn uses it) and, for the exact Hessian, mo_dyn_curv (z, mu) -> Hess(mu . y)."""
        dyn, dyn_src = self._dyn_sx()
        want = [("dyn", "mo_dyn", lambda: [dyn, self._jacobian_sx(), self._adjoint_sx()],
                 ["mo_dyn", "jac_mo_dyn", "adj1_mo_dyn"],
                 _code_key(Transcription._dyn_sx, Transcription._jacobian_sx, Transcription._adjoint_sx),
                 OPTIMIZED)]
        if self._curvature_needed():
            want.append(("curv", "mo_dyn_curv", self._curvature_sx, ["mo_dyn_curv"],
                         _code_key(Transcription._curvature_sx), CURVATURE_BUILD))
        for key, stem, make, names, code, build in want:
            if self._key(key) in self.cache:
                continue
            if not self.compile:
                self.cache[self._key(key)] = {f.name(): f for f in make()}
                continue
            path, queued = choose(stem, lambda b, code=code, stem=stem: (dyn_src, code, stem), make, todo,
                                  optimized=build, mode=self.mode)
            self._queued += queued
            loads.append((self._key(key), names, path))

    def _jacobian_sx(self):
        pt = self._point_symbols(False)
        out_y = ca.SX.sym("out_y", ca.Sparsity(pt.y_expr.numel(), 1))
        J = ca.jacobian(pt.y_expr, pt.z)
        return ca.Function("jac_mo_dyn", [pt.z, out_y], [J], ["z", "out_y"], ["jac_y_z"], {"cse": True})

    def _adjoint_sx(self):
        """adj1_mo_dyn (z, out_y, adj_y) -> adj_z = Jy^T adj_y: reverse mode, a few times the cost of
        the dynamics (the criterion's gradient at every integration point; the Jacobian would cost
        ten times more)."""
        dyn, _ = self._dyn_sx()
        return dyn.reverse(1)

    def _curvature_sx(self):
        pt = self._point_symbols(False)
        mu = ca.SX.sym("mu", pt.y_expr.numel())
        H = ca.hessian(ca.dot(mu, pt.y_expr), pt.z)[0]
        return [ca.Function("mo_dyn_curv", [pt.z, mu], [H], ["z", "mu"], ["c"], {"cse": True})]

    @property
    def n_local(self) -> int:
        lay, p = self.layout, self.problem.spline.degree
        return (p + 1) * (lay.n_joints + 6 * len(lay.wrench_contacts)) + 1

    def _local_matrix(self, basis):
        """(n_z, n_local): z = Lk @ (local coefficients) + constants, Lk from the basis values
        (3 (degree+1): the basis functions' values and first two s-derivatives at the point), as
        a sum of constant 0/1 maps scaled by the basis values (SX or MX, like `basis`)."""
        if "local_maps" not in self.cache:
            lay, p = self.layout, self.problem.spline.degree
            nb, n, n_w = p + 1, lay.n_joints, 6 * len(lay.wrench_contacts)
            n_z = 3 * n + n_w + 1
            maps = []
            for k in range(3 * nb):
                d, i = divmod(k, nb)
                rows = [d * n + j for j in range(n)]
                cols = [i * n + j for j in range(n)]
                if d == 0:  # wrench component c of contact c // 6 (values only)
                    for c in range(n_w):
                        m, comp = divmod(c, 6)
                        rows.append(3 * n + c)
                        cols.append(nb * n + m * 6 * nb + 6 * i + comp)
                maps.append(_sparse_sum(rows, cols, np.ones(len(rows)), (n_z, self.n_local)))
            self.cache["local_maps"] = (maps, _sparse_sum([n_z - 1], [self.n_local - 1], [1.0],
                                                          (n_z, self.n_local)))
        maps, time_map = self.cache["local_maps"]
        Lk = time_map
        for k, E in enumerate(maps):
            Lk = Lk + basis[k] * E
        return Lk

    def _local_transpose_times(self, v, basis):
        """Lk^T v for a column v (n_z,) without forming Lk: Lk is (B_d (x) I) per derivative order
        d, so its joint part is vec(V B) with V = [v_q v_qd v_qdd] (n_joints x 3) and B the
        (3 x degree+1) basis values; a wrench component only takes the values (d = 0). A few MX
        operations instead of a (n_z x n_local) product (the MX virtual machine pays per operation)."""
        lay = self.layout
        nb, n = self.problem.spline.degree + 1, lay.n_joints
        B = ca.reshape(basis, nb, 3).T  # (3, nb): row d = the d-th derivative's basis values
        parts = [ca.vec(ca.mtimes(ca.reshape(v[:3 * n], n, 3), B))]
        for m in range(len(lay.wrench_contacts)):
            vw = v[3 * n + 6 * m: 3 * n + 6 * m + 6]
            parts.append(ca.vec(ca.mtimes(vw, B[0, :])))
        parts.append(v[v.numel() - 1])
        return ca.vertcat(*parts)

    def _union_sparsities(self):
        """Sparsity of Phi_yy, Phi_yz, Phi_zz over every criterion and constraint of the problem
        (the per-group Hessian pieces are projected on it, so one local assembly serves all)."""
        if "union" not in self.cache:
            terms = self.problem.terms
            grp = Group(s=np.zeros(1), w=np.ones(1), con=True, instant=None,
                        blocks=[b for b in terms.blocks if not b.separate],
                        endpoints=list(terms.endpoints))
            H = self._outer_sx(grp)["H"]
            nz = self._point_symbols(True).n_z
            self.cache["union"] = (H[nz:, nz:].sparsity(), H[nz:, :nz].sparsity(), H[:nz, :nz].sparsity())
        return self.cache["union"]

    def _outer_sx(self, grp: Group) -> dict:
        """SX pieces of a group: obj, g with y free, their Lagrangian's Hessian in (z, y)."""
        pt = self._point_symbols(True)
        w = ca.SX.sym("w")
        pp = ca.SX.sym("pp", grp.n_params)
        aux = ca.SX.sym("aux", grp.n_aux)
        obj, g = _point_outputs(self.problem, pt, grp, w, pp, aux)
        lam = ca.SX.sym("lam", g.numel())
        sigma = ca.SX.sym("sigma")
        lag = sigma * obj + (ca.dot(lam, g) if g.numel() else 0)
        # separate groups build their own derivatives (`_separate_functions`)
        H = None if grp.separate else ca.hessian(lag, ca.vertcat(pt.z, pt.y))[0]
        # the Functions' p input: (c_r, friction scale) then the blocks' per-point constants
        return {"pt": pt, "w": w, "obj": obj, "g": g, "lam": lam, "sigma": sigma, "lag": lag, "H": H,
                "p": ca.vertcat(pt.p, pp), "aux": aux}

    def _group_functions(self, grp: Group, todo, loads):
        """Per group (names mo_<tag>...), derivatives in (z, y) only, y free (the dynamics'
        outputs): the chain rule through y = dyn(z) (the dynamics' adjoint, Jacobian, curvature)
        and, for the gradient and Jacobian, the map to local coefficients are done by the MX
        wrappers `_point_gradient` and `_point_jacobian` (sparse products, no generated code: each
        group used to carry its own copy of the dynamics' reverse-mode gradient and of these
        products, half of its C; docs/performance.md, "Cold start"):
        - mo_<tag> (z, y, p, w) -> (obj, g),
        - jac_mo_<tag>, its Jacobian (casadi's convention: inputs (z, y, p, w, out_obj, out_g),
          outputs jac_obj_z, jac_obj_y, ..., jac_g_y, ...): the wrappers' first derivatives, and
          what lets casadi differentiate the NLP graph through the compiled mo_<tag> (IPOPT's
          interface builds that gradient function, even with our own derivative Functions),
        - mo_<tag>_hess (z, y, p, w, lam, sigma) -> (Phi_yy, Phi_yz, Phi_zz, mu) on the union
          sparsities, mu = d Phi / d y."""
        key = self._key("group", *grp.signature)
        if key in self.cache:
            return
        tag = "mo_" + _tag(grp)
        o = self._outer_sx(grp)
        pt, w, obj, g, p = o["pt"], o["w"], o["obj"], o["g"], o["p"]
        nz = pt.n_z
        if grp.separate:
            self._register(key, tag, self._separate_functions(tag, o, grp, self._open_rows(grp)),
                           todo, loads)
            return
        f = ca.Function(tag, [pt.z, pt.y, p, w], [obj, g], ["z", "y", "p", "w"], ["obj", "g"],
                        {"cse": True})
        funs = [f, f.jacobian()]
        sp_yy, sp_yz, sp_zz = self._union_sparsities()
        H = o["H"]
        pieces = [ca.project(H[nz:, nz:], sp_yy), ca.project(H[nz:, :nz], sp_yz),
                  ca.project(H[:nz, :nz], sp_zz), ca.densify(ca.gradient(o["lag"], pt.y))]
        funs.append(ca.Function(tag + "_hess", [pt.z, pt.y, p, w, o["lam"], o["sigma"]], pieces,
                                ["z", "y", "p", "w", "lam", "sigma"], ["hyy", "hyz", "hzz", "mu"],
                                {"cse": True}))
        self._register(key, tag, funs, todo, loads)

    def _open_rows(self, grp: Group):
        """(q, pp, g) of a separate group's rows on the open chains: joint symbols q with no
        closing leg or arm computed from the others (None when the setup closes none)."""
        import dataclasses

        setup = self.problem.setup
        if not (setup.closed_legs or setup.closed_arms):
            return None
        pt = PointSymbols(dataclasses.replace(setup, closed_legs=(), closed_arms=()))
        pp = ca.SX.sym("pp", grp.n_params)
        aux = ca.SX.sym("aux", grp.n_aux)
        _, g = _point_outputs(self.problem, pt, grp, ca.SX(0), pp, aux)
        if ca.depends_on(g, ca.vertcat(pt.q_s, pt.q_ss, pt.T)):
            return None  # rows on more than the joint positions: no open form
        return ca.vertcat(pt.q, aux), pp, g

    @staticmethod
    def _separate_functions(tag, o, grp: Group, open_rows=None) -> list:
        """A separate (kinematic) group's own Functions, none of which touches the dynamics,
        in z-space (the NLP maps them to x with the constant point map z = A x + b, so their
        code stays small): mo_<tag> (z, p) -> g, mo_<tag>_jac (z, p) -> (g, d g / d z) and
        mo_<tag>_hess (z, p, lam) -> triu of the rows' curvature (an empty matrix when the block's
        `curvature` is off). A block with variables of its own (`Block.n_aux`) has them after z in
        its z input (the point map takes them from x). With closed chains (`open_rows`: the rows as g(q_open)), the
        curvature is Jc^T Hess_q(lam . g) Jc + Hess_z(v . q(z)) at v = grad_q(lam . g), Jc = d q
        / d z: the rows' curvature in the joints, then the inverse kinematics' own curvature once
        per point, not once per row (differentiating every row through the legs' and arms'
        inverse kinematics twice made the code ~6x larger). Leaving the second term out (as
        before) stalled the Talos lift: an inexact Hessian, IPOPT regularized every step and
        crept (400 iterations unconverged; exact: 59)."""
        pt, g, p, lam, aux = o["pt"], o["g"], o["p"], o["lam"], o["aux"]
        z = ca.vertcat(pt.z, aux)
        n_aux = aux.numel()
        curvature = grp.blocks[0].curvature
        if ca.depends_on(g, pt.y):
            raise ValueError(f"separate block '{tag}' depends on the dynamics outputs")
        f = ca.Function(tag, [z, p], [g], ["z", "p"], ["g"], {"cse": True})
        if not curvature:
            H = ca.SX(z.numel(), z.numel())
        elif open_rows is None:
            H = ca.triu(ca.hessian(ca.dot(lam, g), z)[0])
        else:  # open_rows' variables: the open chains' joints, then the block's own variables
            q_open, pp_open, g_open = open_rows
            lag_open = ca.dot(lam, g_open)
            h_open = ca.Function("h_open", [q_open, pp_open, lam],
                                 [ca.hessian(lag_open, q_open)[0], ca.gradient(lag_open, q_open)])
            Hq, v = h_open(ca.vertcat(pt.q, aux), p[2:], lam)
            n_q = pt.q.numel()
            vs = ca.SX.sym("v", n_q)
            ik_curv = ca.Function("ik_curv", [pt.z, vs], [ca.hessian(ca.dot(vs, pt.q), pt.z)[0]])
            Jc = ca.diagcat(ca.jacobian(pt.q, pt.z), ca.SX.eye(n_aux)) if n_aux else ca.jacobian(pt.q, pt.z)
            H = ca.mtimes(Jc.T, ca.mtimes(Hq, Jc))
            H = ca.triu(H + ca.diagcat(ik_curv(pt.z, v[:n_q]), ca.SX(n_aux, n_aux)))
        return [f, f.jacobian(),  # jac_<tag>: casadi's MX AD through the compiled code uses it
                ca.Function(tag + "_jac", [z, p], [g, ca.jacobian(g, z)], ["z", "p"], ["g", "jac"],
                            {"cse": True}),
                ca.Function(tag + "_hess", [z, p, lam], [H], ["z", "p", "lam"], ["h"], {"cse": True})]

    def _register(self, key, stem, funs, todo, loads):
        """Interpreted: keep the SX Functions; compiled: one library keyed by its C source."""
        if not self.compile:
            self.cache[key] = {f.name(): f for f in funs}
            return
        sources: dict = {}

        def source(build):
            if build.stack not in sources:
                sources[build.stack] = generate(funs, build.stack)
            return (sources[build.stack],)

        path, queued = choose(stem, source, lambda: funs, todo, mode=self.mode)
        self._queued += queued
        loads.append((key, [f.name() for f in funs], path))

    def _local_function(self, todo, loads):
        """mo_hess_local (jy, hyy, hyz, hzz, c, basis) -> triu(M), M = Lk^T H Lk with
        H = Jy^T Phi_yy Jy + Jy^T Phi_yz + Phi_zy Jy + Phi_zz + c (c: the dynamics' curvature, or
        nothing for Gauss-Newton): the per-point Hessian in local coefficients (upper triangle).

        Two Functions, each compiled on its own (half the compiler's memory, in parallel): <stem>_h
        (jy, hyy, hyz, hzz, c) -> triu(H) and <stem>_m (triu(H), basis) -> triu(M); mo_hess_local
        is their composition (MX, `_local_composition`)."""
        curv = self._curvature_needed()
        key = self._key("local", curv)
        if key in self.cache or self._key("local_h", curv) in self.cache:
            return
        dyn, dyn_src = self._dyn_sx()
        sp_jy = dyn.sparsity_jac(0, 0)
        nz = dyn.size1_in(0)
        sp_c = self._curvature_sparsity() if curv else ca.Sparsity(nz, nz)
        sp_yy, sp_yz, sp_zz = self._union_sparsities()
        stem = "mo_hess_local" if curv else "mo_hess_local_gn"

        memo: list = []

        def make_h():
            if memo:
                return memo
            jy = ca.SX.sym("jy", sp_jy)
            hyy, hyz, hzz = ca.SX.sym("hyy", sp_yy), ca.SX.sym("hyz", sp_yz), ca.SX.sym("hzz", sp_zz)
            c = ca.SX.sym("c", sp_c)
            # only upper triangles reach the output, so the symmetric halves are computed once
            cross = ca.mtimes(jy.T, hyz)
            U = ca.triu(ca.mtimes(jy.T, ca.mtimes(hyy, jy)) + cross + cross.T + hzz + c)
            memo.append(ca.Function(stem + "_h", [jy, hyy, hyz, hzz, c], [U],
                                    ["jy", "hyy", "hyz", "hzz", "c"], ["u"], {"cse": True}))
            return memo

        def make_m():
            U = ca.SX.sym("u", make_h()[0].sparsity_out(0))
            basis = ca.SX.sym("basis", 3 * (self.problem.spline.degree + 1))
            H = U + ca.triu(U, False).T
            Lk = self._local_matrix(basis)
            M = ca.triu(ca.mtimes(Lk.T, ca.mtimes(H, Lk)))
            return [ca.Function(stem + "_m", [U, basis], [M], ["u", "basis"], ["m"], {"cse": True})]

        if not self.compile:
            self._register(self._key("local_h", curv), stem + "_h", make_h(), todo, loads)
            self._register(self._key("local_m", curv), stem + "_m", make_m(), todo, loads)
            return
        code = _code_key(Transcription._local_function, Transcription._local_matrix)
        parts = (dyn_src, code, stem, str(self.n_local),
                 *(_sparsity_text(sp) for sp in (sp_jy, sp_c, sp_yy, sp_yz, sp_zz)))
        for part, make in (("_h", make_h), ("_m", make_m)):
            path, queued = choose(stem + part, lambda b, part=part: parts + (part,), make, todo,
                                  mode=self.mode)
            self._queued += queued
            loads.append((self._key("local" + part, curv), [stem + part], path))

    def _local_composition(self):
        """mo_hess_local = <stem>_m(<stem>_h(jy, hyy, hyz, hzz, c), basis), an MX Function."""
        curv = self._curvature_needed()
        key = self._key("local", curv)
        if key in self.cache:
            return
        stem = "mo_hess_local" if curv else "mo_hess_local_gn"
        h = self._fn("local_h", curv)[stem + "_h"]
        m = self._fn("local_m", curv)[stem + "_m"]
        ins = [ca.MX.sym(h.name_in(i), h.sparsity_in(i)) for i in range(h.n_in())]
        basis = ca.MX.sym("basis", m.sparsity_in(1))
        self.cache[key] = {stem: ca.Function(stem, ins + [basis], [m(h(*ins), basis)],
                                             [h.name_in(i) for i in range(h.n_in())] + ["basis"], ["m"])}

    def _curvature_sparsity(self) -> ca.Sparsity:
        """Structural sparsity of Hess_z(mu . y), from the reverse-mode gradient (cheap)."""
        if "curv_sparsity" not in self.cache:
            pt = self._point_symbols(False)
            mu = ca.SX.sym("mu", pt.y_expr.numel())
            grad = ca.gradient(ca.dot(mu, pt.y_expr), pt.z)
            sp = ca.Function("grad_mu_y", [pt.z, mu], [grad]).sparsity_jac(0, 0, False, True)
            self.cache["curv_sparsity"] = sp
        return self.cache["curv_sparsity"]

    # ---- linear maps -------------------------------------------------------------------------
    def point_map(self, s: np.ndarray, aux: tuple[int, int] = (0, 0)):
        """Sparse A (n_z*N, n_x) and b with z_k stacked: z = A x + b (z_k contiguous). `aux`:
        (first x index, count per point) of a separate block's own variables, appended to each
        z_k (n_z then counts them)."""
        lay, prob = self.layout, self.problem
        n, N = lay.n_joints, len(s)
        B = [prob.spline.basis(s, d) for d in range(3)]
        Bw = prob.wrench_spline.basis(s) if prob.wrench_spline else None
        n_w = 6 * len(lay.wrench_contacts)
        n_z = 3 * n + n_w + 1
        rows, cols, vals = [], [], []
        b = np.zeros(n_z * N)
        Pj = lay.P
        for k in range(N):
            base = k * n_z
            for d in range(3):
                # q^(d)_k[j] = sum_i B[d][k, i] * C[i, j]; C[i, j] = P[i*n + j] @ x + c0[i*n + j]
                for i in np.flatnonzero(B[d][k]):
                    bik = B[d][k, i]
                    block = Pj[i * n:(i + 1) * n]
                    r, c = np.nonzero(block)
                    rows.extend(base + d * n + r)
                    cols.extend(c)
                    vals.extend(bik * block[r, c])
                    b[base + d * n: base + (d + 1) * n] += bik * lay.c0[i * n:(i + 1) * n]
            for m in range(len(lay.wrench_contacts)):
                sl = lay.wrench_slice(m)
                for i in np.flatnonzero(Bw[k]):
                    for comp in range(6):
                        rows.append(base + 3 * n + 6 * m + comp)
                        cols.append(sl.start + 6 * i + comp)
                        vals.append(Bw[k, i])
            if lay.free_time:
                rows.append(base + n_z - 1)
                cols.append(lay.time_index)
                vals.append(1.0)
            else:
                b[base + n_z - 1] = prob.duration
        start, n_aux = aux
        if n_aux:  # z_k grows by the point's own variables: re-index its rows
            rows = np.asarray(rows, int)
            k, r = np.divmod(rows, n_z)
            rows = list(k * (n_z + n_aux) + r) + [k_ * (n_z + n_aux) + n_z + i
                                                  for k_ in range(N) for i in range(n_aux)]
            cols = list(cols) + [start + k_ * n_aux + i for k_ in range(N) for i in range(n_aux)]
            vals = list(vals) + [1.0] * (N * n_aux)
            b = np.concatenate([np.concatenate([b[k_ * n_z:(k_ + 1) * n_z], np.zeros(n_aux)])
                                for k_ in range(N)])
            n_z += n_aux
        return _sparse_sum(rows, cols, vals, (n_z * N, self.n_x)), ca.DM(b), n_z

    def local_basis(self, s: np.ndarray):
        """(starts (N,), basis (3 (degree+1), N)): per point the first index of its degree+1
        non-zero basis functions and their values and s-derivatives (the `basis` input)."""
        spline = self.problem.spline
        nb = spline.degree + 1
        B = [spline.basis(s, d) for d in range(3)]
        starts = np.zeros(len(s), int)
        vals = np.zeros((3 * nb, len(s)))
        for k in range(len(s)):
            nz = np.flatnonzero(np.any([np.abs(Bd[k]) > 0 for Bd in B], axis=0))
            start = min(int(nz.min()) if nz.size else 0, spline.n - nb)
            if nz.size and nz.max() >= start + nb:
                raise AssertionError("B-spline basis with more than degree+1 non-zero functions")
            starts[k] = start
            for d in range(3):
                vals[d * nb:(d + 1) * nb, k] = B[d][k, start:start + nb]
        return starts, vals

    def local_to_x(self, start: int) -> np.ndarray:
        """x index of each local coefficient at a point whose basis starts at `start` (-1: constant)."""
        lay = self.layout
        nb = self.problem.spline.degree + 1
        n = lay.n_joints
        out = np.full(self.n_local, -1, int)
        for i in range(nb):
            for j in range(n):
                cols = np.flatnonzero(lay.P[(start + i) * n + j])
                if cols.size:
                    out[i * n + j] = cols[0]
        for m in range(len(lay.wrench_contacts)):
            sl = lay.wrench_slice(m)
            for i in range(nb):
                for comp in range(6):
                    out[nb * n + m * 6 * nb + 6 * i + comp] = sl.start + 6 * (start + i) + comp
        if lay.free_time:
            out[-1] = lay.time_index
        return out

    def _scatter(self, starts) -> ca.DM:
        """(len(starts) * n_local, n_x) 0/1: stacked local coefficients -> x."""
        rows, cols = [], []
        L = self.n_local
        for k, start in enumerate(starts):
            idx = self.local_to_x(int(start))
            keep = np.flatnonzero(idx >= 0)
            rows.extend(k * L + keep)
            cols.extend(idx[keep])
        return _sparse_sum(rows, cols, np.ones(len(rows)), (len(starts) * L, self.n_x))

    def _mapped(self, fun, N: int, heavy: bool = True):
        """fun.map over N points; in threads for the heavy per-point Functions (Jacobian and
        Hessian points: ~0.1-0.3 ms each), serially for the cheap ones (threads cost more)."""
        if heavy and self.threads > 1 and N > 1:
            return fun.map(N, "thread", min(self.threads, N))
        return fun.map(N, "serial")

    # ---- NLP ---------------------------------------------------------------------------------
    def _build(self):
        lay, prob = self.layout, self.problem
        self._allocate_aux()
        x = ca.MX.sym("x", self.n_x)
        p = ca.MX.sym("p", 2)
        T = x[lay.time_index] if lay.free_time else prob.duration
        dyn = self._fn("dyn")["mo_dyn"]
        f = 0
        g_parts, lbg, ubg = [], [], []
        self.g_index = []  # (label, group or None, slice)
        # coefficient-level linear constraints (convex hull of the derivative spline)
        lbx, ubx = np.full(self.n_x, -np.inf), np.full(self.n_x, np.inf)
        for grp, block, start in self.aux_slots:
            N = len(grp.s)
            lbx[start:start + N * block.n_aux] = np.tile(block.aux_lb, N)
            ubx[start:start + N * block.n_aux] = np.tile(block.aux_ub, N)
        for cb in prob.terms.coefficient_bounds:
            if cb.order == 0:
                for col in range(lay.n_joint_vars):
                    j = int(np.flatnonzero(lay.P[:, col])[0]) % lay.n_joints
                    lbx[col] = max(lbx[col], cb.lower[j])
                    ubx[col] = min(ubx[col], cb.upper[j])
            else:
                D = prob.spline.derivative_matrix(1)  # (n-1, n)
                Cm = ca.reshape(ca.mtimes(_sparse_dm(lay.P), x[: lay.n_joint_vars]) + ca.DM(lay.c0),
                                lay.n_joints, lay.n_coef)
                Dq = ca.mtimes(Cm, ca.DM(D).T)  # (n_joints, n_coef-1): coefficients of q_s
                qd_max = ca.DM(cb.upper)
                lim = ca.repmat(qd_max * T, 1, D.shape[0])
                start = sum(int(part.numel()) for part in g_parts)
                rows = ca.vertcat(ca.vec(Dq - lim), ca.vec(-Dq - lim))
                g_parts.append(rows)
                lbg.append(np.full(rows.numel(), -np.inf))
                ubg.append(np.zeros(rows.numel()))
                self.g_index.append((cb.name, None, slice(start, start + rows.numel())))
        self.n_linear_g = sum(int(part.numel()) for part in g_parts)
        self.linear_g = ca.vertcat(*g_parts) if g_parts else ca.MX(0, 1)
        self.lbx0, self.ubx0 = lbx, ubx
        if lay.free_time:
            lbx[lay.time_index], ubx[lay.time_index] = prob.duration_bounds
        self.maps = []
        for grp in self.groups:
            N = len(grp.s)
            A, b, n_z = self.point_map(grp.s, self._aux_of.get(id(grp), (0, 0)))
            Z = ca.reshape(ca.mtimes(A, x) + b, n_z, N)
            outer = self._fn("group", *grp.signature)["mo_" + _tag(grp)]
            if grp.separate:
                Y = None
                G = self._mapped(outer, N, heavy=False)(Z, self._p(grp, p))
            else:
                Y = self._mapped(dyn, N, heavy=False)(Z)
                OBJ, G = self._mapped(outer, N, heavy=False)(Z, Y, self._p(grp, p), ca.DM(grp.w).T)
                f = f + ca.sum2(OBJ)
            if grp.n_g:
                start = sum(int(part.numel()) for part in g_parts)
                g_parts.append(ca.vec(G))
                lbg.append(np.tile(np.concatenate([b_.lb for b_, _, _ in grp.rows]), N))
                ubg.append(np.tile(np.concatenate([b_.ub for b_, _, _ in grp.rows]), N))
                self.g_index.append(("group", grp, slice(start, start + grp.n_g * N)))
            starts, basis = self.local_basis(grp.s)
            self.maps.append((grp, A, b, n_z, Z, Y, starts, ca.DM(basis)))
        self.time_cost = sum(tc.weight for tc in prob.terms.time_costs)
        if self.time_cost:
            f = f + self.time_cost * T
        self.x, self.p, self.f = x, p, f
        self.g = ca.vertcat(*g_parts) if g_parts else ca.MX(0, 1)
        self.lbg = np.concatenate(lbg) if lbg else np.zeros(0)
        self.ubg = np.concatenate(ubg) if ubg else np.zeros(0)
        self.lbx, self.ubx = lbx, ubx

    def _allocate_aux(self):
        """x indices of the separate blocks' own per-point variables, after the layout's
        (`aux_slots`: (group, block, first index); `n_x` counts them)."""
        self.aux_slots, self._aux_of = [], {}
        n = self.layout.n_x
        for grp in self.groups:
            if grp.n_aux:
                self.aux_slots.append((grp, grp.blocks[0], n))
                self._aux_of[id(grp)] = (n, grp.n_aux)
                n += grp.n_aux * len(grp.s)
        self.n_x = n

    def aux_keys(self) -> list:
        """One key per variable after the layout's: (block name, s, index), so a variable at the
        same point of another transcription (refinement points added) starts where it ended."""
        return [(block.name, round(float(s), 9), name) for grp, block, _ in self.aux_slots
                for s in grp.s for name in (block.aux_names or range(block.n_aux))]

    def full_x(self, x, keys=None) -> np.ndarray:
        """x with this transcription's own variables: the layout's part of x, then the values of
        x's own variables with the same key (`keys`: the aux_keys of x's transcription), the rest
        from each block's `aux_init` at the layout part's solution."""
        from .solve import solution_from_x

        x = np.asarray(x, float)
        n = self.layout.n_x
        old = dict(zip(keys or [], x[n:])) if keys and len(x) == n + len(keys) else {}
        out = np.concatenate([x[:n], np.zeros(self.n_x - n)])
        new_keys = self.aux_keys()
        sol = (solution_from_x(self.problem, out, self.s_con)
               if any(k not in old for k in new_keys) else None)
        at = n
        for grp, block, start in self.aux_slots:
            m = block.n_aux
            here = new_keys[at - n:at - n + m * len(grp.s)]
            init = (np.asarray(block.aux_init(sol, grp.s), float).ravel()
                    if any(k not in old for k in here) else None)
            out[start:start + m * len(grp.s)] = [old[k] if k in old else init[i] for i, k in enumerate(here)]
            at += m * len(grp.s)
        return out

    def full_lam_x(self, lam_x, keys=None) -> np.ndarray:
        """Bound multipliers in this transcription's x: the layout's, then by key (else 0)."""
        n = self.layout.n_x
        lam_x = np.asarray(lam_x, float)
        old = dict(zip(keys or [], lam_x[n:])) if keys and len(lam_x) == n + len(keys) else {}
        return np.concatenate([lam_x[:n], [old.get(k, 0.0) for k in self.aux_keys()]])

    def _p(self, grp: Group, p):
        """The p input of a group's mapped Functions: (c_r, friction scale) at every point, then
        the blocks' per-point constants (numbers, computed once per transcription)."""
        N = len(grp.s)
        if not grp.n_params:
            return ca.repmat(p, 1, N)
        key = id(grp)
        if key not in self._params:
            self._params[key] = ca.DM(grp.params())
        return ca.vertcat(ca.repmat(p, 1, N), self._params[key])

    def _time_gradient(self) -> ca.DM:
        e = np.zeros(self.n_x)
        if self.layout.free_time:
            e[self.layout.time_index] = self.time_cost
        return ca.DM(e)

    def grad_f_function(self) -> ca.Function:
        """grad_f for nlpsol: (x, p) -> (f, grad_f_x), from the per-point gradients."""
        x, p = self.x, self.p
        f, grad = 0, self._time_gradient()
        for grp, A, b, n_z, Z, Y, starts, basis in self.maps:
            if grp.separate:
                continue  # rows only
            N = len(grp.s)
            point = self._point_gradient(grp)
            OBJ, GL = self._mapped(point, N, heavy=False)(Z, self._p(grp, p), ca.DM(grp.w).T, basis)
            f = f + ca.sum2(OBJ)
            grad = grad + ca.mtimes(self._scatter(starts).T, ca.vec(GL))
        if self.time_cost:
            f = f + self.time_cost * (x[self.layout.time_index] if self.layout.free_time
                                      else self.problem.duration)
        return ca.Function("nlp_grad_f", [x, p], [f, grad], ["x", "p"], ["f", "grad_f_x"])

    def jac_g_function(self) -> ca.Function:
        """jac_g for nlpsol: (x, p) -> (g, jac_g_x): per-point Jacobians in local coefficients,
        scattered to x. The dynamics' Jacobian is evaluated only at points with constraints."""
        x, p = self.x, self.p
        g_parts = [self.linear_g] if self.n_linear_g else []
        J_parts = [ca.jacobian(self.linear_g, x)] if self.n_linear_g else []
        jac_dyn = self._fn("dyn")["jac_mo_dyn"]
        out_y = ca.MX.zeros(jac_dyn.sparsity_in(1))
        L = self.n_local
        for grp, A, b, n_z, Z, Y, starts, basis in self.maps:
            if not grp.n_g:
                continue
            N = len(grp.s)
            if grp.separate:  # z-space Jacobians, mapped to x by the point map A
                fj = self._fn("group", *grp.signature)["mo_" + _tag(grp) + "_jac"]
                G, JZ = self._mapped(fj, N)(Z, self._p(grp, p))
                g_parts.append(ca.vec(G))
                blocks = ca.diagcat(*ca.horzsplit(JZ, n_z)) if N > 1 else JZ
                J_parts.append(ca.mtimes(blocks, A))
                continue
            point = self._point_jacobian(grp, jac_dyn, out_y)
            G, JL = self._mapped(point, N)(Z, self._p(grp, p), ca.DM(grp.w).T, basis)
            g_parts.append(ca.vec(G))
            blocks = ca.diagcat(*ca.horzsplit(JL, L)) if N > 1 else JL
            J_parts.append(ca.mtimes(blocks, self._scatter(starts)))
        g = ca.vertcat(*g_parts) if g_parts else ca.MX(0, 1)
        J = ca.vertcat(*J_parts) if J_parts else ca.MX(0, self.n_x)
        return ca.Function("nlp_jac_g", [x, p], [g, J], ["x", "p"], ["g", "jac_g_x"])

    def _group_jacobian(self, grp, z, y, p, w) -> dict:
        """{output name: MX} of jac_mo_<tag> at (z, y, p, w) (jac_obj_z, jac_g_y, ...)."""
        fns = self._fn("group", *grp.signature)
        f, jf = fns["mo_" + _tag(grp)], fns["jac_mo_" + _tag(grp)]
        outs = jf(z, y, p, w, *(ca.MX.zeros(jf.sparsity_in(i)) for i in (4, 5)))
        obj, g = f(z, y, p, w)
        return {"obj": obj, "g": g, **dict(zip(jf.name_out(), outs))}

    def _point_gradient(self, grp):
        """(z, p, w, basis) -> (obj, d obj / d local) = Lk^T (d obj/dz + Jy^T d obj/dy), the
        second term by the dynamics' reverse mode (adj1_mo_dyn)."""
        key = self._key("point_grad", *grp.signature)
        if key not in self.cache:
            fns = self._fn("dyn")
            dyn, adj = fns["mo_dyn"], fns["adj1_mo_dyn"]
            z = ca.MX.sym("z", dyn.size1_in(0))
            p, w = ca.MX.sym("p", 2 + grp.n_params), ca.MX.sym("w")
            basis = ca.MX.sym("basis", 3 * (self.problem.spline.degree + 1))
            y = dyn(z)
            d = self._group_jacobian(grp, z, y, p, w)
            obj = d["obj"]
            grad = d["jac_obj_z"].T + adj(z, y, ca.densify(d["jac_obj_y"].T))
            self.cache[key] = ca.Function("mo_point_grad_" + _tag(grp), [z, p, w, basis],
                                          [obj, self._local_transpose_times(grad, basis)])
        return self.cache[key]

    def _point_jacobian(self, grp, jac_dyn, out_y):
        """(z, p, w, basis) -> (g, d g / d local) = (dg/dz + dg/dy Jy) Lk."""
        key = self._key("point_jac", *grp.signature)
        if key not in self.cache:
            dyn = self._fn("dyn")["mo_dyn"]
            z = ca.MX.sym("z", dyn.size1_in(0))
            p, w = ca.MX.sym("p", 2 + grp.n_params), ca.MX.sym("w")
            basis = ca.MX.sym("basis", 3 * (self.problem.spline.degree + 1))
            d = self._group_jacobian(grp, z, dyn(z), p, w)
            g = d["g"]
            dg = d["jac_g_z"] + ca.mtimes(d["jac_g_y"], jac_dyn(z, out_y))
            self.cache[key] = ca.Function("mo_point_jac_" + _tag(grp), [z, p, w, basis],
                                          [g, ca.mtimes(dg, self._local_matrix(basis))])
        return self.cache[key]

    def hessian_function(self):
        """hess_lag for nlpsol: (x, p, lam_f, lam_g) -> triu(H).

        Per point M_k = Lk^T H_k Lk in local coefficients (upper triangle); every non-zero of
        every M_k is added to its entry of triu(H) by one constant sparse matrix (one non-zero per
        column: `_hessian_scatter`), so the assembly costs one pass over the per-point values."""
        x, p = self.x, self.p
        lam_f = ca.MX.sym("lam_f")
        lam_g = ca.MX.sym("lam_g", self.g.numel())
        offsets = {id(grp): sl for label, grp, sl in self.g_index if grp is not None}
        values = []
        for grp, A, b, n_z, Z, Y, starts, basis in self.maps:
            N = len(grp.s)
            if grp.n_g:
                sl = offsets[id(grp)]
                LAM = ca.reshape(lam_g[sl.start:sl.stop], grp.n_g, N)
            else:
                LAM = ca.MX(0, N)
            if grp.separate:  # z-space: _hessian_scatter maps it to x
                hf = self._fn("group", *grp.signature)["mo_" + _tag(grp) + "_hess"]
                M = self._mapped(hf, N)(Z, self._p(grp, p), LAM)
            else:
                point = self._point_hessian(grp)
                M = self._mapped(point, N)(Z, self._p(grp, p), ca.DM(grp.w).T, LAM,
                                           ca.repmat(lam_f, 1, N), basis)
            values.append(M.nz[:])  # block k's non-zeros follow block k-1's (column-major)
        sp, Q = self._hessian_scatter()
        H = ca.MX(sp, ca.mtimes(Q, ca.vertcat(*values))) if values else ca.MX(self.n_x, self.n_x)
        return ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [H],
                           ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])

    def _hessian_scatter(self):
        """(sparsity of triu(H), Q): triu(H)'s non-zeros = Q @ (the non-zeros of every point's
        upper-triangular M_k, in the order of `self.maps` and of the points). A local pair (r, c)
        goes to x pair (min, max) of its coefficients' x indices; an off-diagonal local pair whose
        coefficients are one x variable (tied coefficients) lands on the diagonal twice. A
        separate group's values are z-space (`_z_hessian_targets`): each may reach several
        x pairs."""
        local = next(iter(self._fn("local", self._curvature_needed()).values()))
        r_l, c_l = np.array(local.sparsity_out(0).get_triplet())
        cols, targets, weights = [], [], []  # one entry per (value, x pair) contribution
        n_values = 0
        for grp, A, b, n_z, Z, Y, starts, basis in self.maps:
            if grp.separate:
                hf = self._fn("group", *grp.signature)["mo_" + _tag(grp) + "_hess"]
                v, t, w = self._z_hessian_targets(hf.sparsity_out(0), A, n_z, len(grp.s))
                cols.append(v + n_values)
                targets.append(t)
                weights.append(w)
                n_values += hf.sparsity_out(0).nnz() * len(grp.s)
                continue
            for start in starts:
                idx = self.local_to_x(int(start))
                a, c = idx[r_l], idx[c_l]
                keep = (a >= 0) & (c >= 0)
                lo, hi = np.minimum(a, c), np.maximum(a, c)
                w = np.where((r_l != c_l) & (lo == hi), 2.0, 1.0)
                cols.append(n_values + np.flatnonzero(keep))
                targets.append((lo * self.n_x + hi)[keep])
                weights.append(w[keep])
                n_values += len(r_l)
        cols = np.concatenate(cols) if cols else np.zeros(0, int)
        targets = np.concatenate(targets) if targets else np.zeros(0, int)
        weights = np.concatenate(weights) if weights else np.zeros(0)
        used = np.unique(targets)
        n = self.n_x
        rows_h, cols_h = used // n, used % n  # (row <= col): upper triangle
        sp = ca.Sparsity.triplet(n, n, rows_h.tolist(), cols_h.tolist())
        # position of each (row, col) among sp's non-zeros (column-major)
        order = np.lexsort((rows_h, cols_h))
        pos = np.empty(len(used), int)
        pos[order] = np.arange(len(used))
        row_of = pos[np.searchsorted(used, targets)]
        Q = _sparse_sum(row_of, cols, weights, (len(used), n_values))
        return sp, Q

    def _z_hessian_targets(self, sp_z: ca.Sparsity, A: ca.DM, n_z: int, N: int):
        """(value index, target, weight) arrays for N stacked triu(H_z) blocks (sparsity sp_z
        each, values in that order) into triu(H_x), H_x = sum_k A_k^T H_z,k A_k with A_k the
        point map's rows of point k. A stored (i, j), i < j, stands for H_ij and H_ji, so each
        x pair (r, c) from A_ki[r] A_kj[c] is added once (twice on the diagonal r == c);
        i == j counts each unordered x pair once. target = row * n_x + col, row <= col."""
        from scipy.sparse import csr_matrix

        n = self.n_x
        Acsr = csr_matrix(ca.DM(A).sparse())  # never dense: with own variables x is large
        ri, ci = np.array(sp_z.get_triplet())
        nnz = len(ri)
        vals, targets, weights = [], [], []
        for k in range(N):
            for v, (i, j) in enumerate(zip(ri, ci)):
                ra = Acsr.indices[Acsr.indptr[k * n_z + i]:Acsr.indptr[k * n_z + i + 1]]
                va = Acsr.data[Acsr.indptr[k * n_z + i]:Acsr.indptr[k * n_z + i + 1]]
                rb = Acsr.indices[Acsr.indptr[k * n_z + j]:Acsr.indptr[k * n_z + j + 1]]
                vb = Acsr.data[Acsr.indptr[k * n_z + j]:Acsr.indptr[k * n_z + j + 1]]
                r, c = np.meshgrid(ra, rb, indexing="ij")
                w = np.outer(va, vb)
                r, c, w = r.ravel(), c.ravel(), w.ravel()
                if i == j:
                    keep = r <= c
                    r, c, w = r[keep], c[keep], w[keep]
                else:
                    w = np.where(r == c, 2.0 * w, w)
                vals.append(np.full(len(r), k * nnz + v))
                targets.append(np.minimum(r, c) * n + np.maximum(r, c))
                weights.append(w)
        if not vals:
            return np.zeros(0, int), np.zeros(0, int), np.zeros(0)
        return np.concatenate(vals), np.concatenate(targets), np.concatenate(weights)

    def _point_hessian(self, grp: Group):
        """(z, p, w, lam, sigma, basis) -> M_k: chain rule through y = dyn(z), exact or GN."""
        curv_here = self.hessian == "exact" or (self.hessian == "exact-constraints" and grp.n_g > 0)
        key = self._key("point_hess", self.hessian, *grp.signature)
        if key not in self.cache:
            fns = self._fn("dyn")
            dyn, jac_dyn = fns["mo_dyn"], fns["jac_mo_dyn"]
            hf = self._fn("group", *grp.signature)["mo_" + _tag(grp) + "_hess"]
            curv = self._curvature_needed()
            local = self._fn("local", curv)["mo_hess_local" if curv else "mo_hess_local_gn"]
            z = ca.MX.sym("z", dyn.size1_in(0))
            p, w = ca.MX.sym("p", 2 + grp.n_params), ca.MX.sym("w")
            lam = ca.MX.sym("lam", grp.n_g)
            sigma = ca.MX.sym("sigma")
            basis = ca.MX.sym("basis", local.size1_in(5))
            y = dyn(z)
            jy = jac_dyn(z, ca.MX.zeros(jac_dyn.sparsity_in(1)))
            hyy, hyz, hzz, mu = hf(z, y, p, w, lam, sigma)
            if curv_here:
                c = self._fn("curv")["mo_dyn_curv"](z, mu)
            else:
                c = ca.MX.zeros(local.sparsity_in(4))
            M = local(jy, hyy, hyz, hzz, c, basis)
            self.cache[key] = ca.Function("mo_point_hess_" + _tag(grp), [z, p, w, lam, sigma, basis], [M])
        return self.cache[key]

    def row_keys(self) -> list:
        """One hashable key per row of g: (term name, s or None, row within the term): rows of
        another transcription of the same problem with the same key are the same constraint (to
        carry multipliers over when constraint or refinement points are added; a block's row at s
        has the same key whether s is a constraint point or one of the block's refinement points)."""
        keys = [None] * self.g.numel()
        for label, grp, sl in self.g_index:
            if grp is None:
                for i in range(sl.stop - sl.start):
                    keys[sl.start + i] = (label, None, i)
                continue
            row = sl.start
            for s in grp.s:
                for block, _, size in grp.rows:
                    # labelled rows (e.g. collision pairs) keep their key when rows come or go
                    labels = block.labels if len(block.labels) == size else range(size)
                    for label in labels:
                        keys[row] = (block.name, round(float(s), 9), label)
                        row += 1
        return keys

    def nlp(self) -> dict:
        return {"x": self.x, "p": self.p, "f": self.f, "g": self.g}

    def solver_functions(self, hessian: bool = True) -> dict:
        """nlpsol options with this transcription's own derivative Functions."""
        opts = {"grad_f": self.grad_f_function(), "jac_g": self.jac_g_function()}
        if hessian:
            opts["hess_lag"] = self.hessian_function()
        return opts
