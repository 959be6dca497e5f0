"""The per-point Functions of a `Transcription`: their symbolic build (the dynamics and its
derivatives, each group's outputs and their derivatives in (z, y)), compiled libraries scheduled
while the next ones are built (`compiled.LibraryBuilder`, `compiled.choose`), the cache that keeps
them across transcriptions of one problem, and their evaluation mapped over a group's points."""

from __future__ import annotations

import time

import casadi as ca

from ...core.cache import content_hash
from ...problem.point import PointSymbols
from ..compiled import OPTIMIZED, Build, LibraryBuilder, choose, compile_mode, generate
from ..compiled import load as load_external
from .groups import Group, _point_outputs, _tag

# Options of the separate blocks' derivatives and the local Hessian assembly: no common-
# subexpression elimination (casadi's `cse`). It took 45 of the kick's 60 s of symbolic build (20 s
# on the self-collision block's Hessian alone), in every run and again when a round rebuilds a
# block, for 2-10% fewer instructions; on these Functions it changes no bit (tests/test_sx_options.py).
# The dynamics, its Jacobian and curvature and the groups keep `cse`: their graphs are
# differentiated further, or it changes their round-off and with it the solver's path
# (docs/performance.md, "Cold start").
SX_OPTIONS: dict = {}

# The curvature's optimized build: casadi's avoid_stack (work values in the work array): measured
# 2.3x faster per call than with local variables at -O1 on Talos (docs/performance.md, "Cold start")
CURVATURE_BUILD = Build("-O1", stack=True)


def _code_key(*methods) -> str:
    """Hash of the source of the methods that build a large per-point Function: with the C source
    of the dynamics it keys the libraries of the dynamics' Jacobian, curvature and local assembly,
    so a warm run loads them without building their symbolic graphs (and an edit of that code
    builds new ones)."""
    import inspect

    return content_hash(*(inspect.getsource(m) for m in methods))


def _sparsity_text(sp: ca.Sparsity) -> str:
    return f"{sp.size1()}x{sp.size2()}:{list(sp.colind())}:{list(sp.row())}"


class FunctionFactory:
    """Per-point Functions of a `Transcription` (a mixin: reads `problem`, `groups`, `hessian`,
    `compile`, `threads`, `progress`, `cache`, `timing`; the Hessian's local assembly is
    `hessian.HessianAssembly`'s). The sources of `_dyn_sx`, `_jacobian_sx`, `_adjoint_sx` and
    `_curvature_sx` are part of their libraries' keys (`_code_key`): an edit, or a move that
    changes their indentation, builds new libraries."""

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
            from ...core.phases import announce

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
            from ...core.phases import announce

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
                 _code_key(FunctionFactory._dyn_sx, FunctionFactory._jacobian_sx,
                           FunctionFactory._adjoint_sx),
                 OPTIMIZED)]
        if self._curvature_needed():
            want.append(("curv", "mo_dyn_curv", self._curvature_sx, ["mo_dyn_curv"],
                         _code_key(FunctionFactory._curvature_sx), CURVATURE_BUILD))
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
                            dict(SX_OPTIONS)),
                ca.Function(tag + "_hess", [z, p, lam], [H], ["z", "p", "lam"], ["h"], dict(SX_OPTIONS))]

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

    def _mapped(self, fun, N: int, heavy: bool = True):
        """fun.map over N points; in threads for the heavy per-point Functions (Jacobian and
        Hessian points: ~0.1-0.3 ms each), serially for the cheap ones (threads cost more)."""
        if heavy and self.threads > 1 and N > 1:
            return fun.map(N, "thread", min(self.threads, N))
        return fun.map(N, "serial")
