"""Perturbed worlds: the robot and its references changed the way a real HOAP-1 differs
from the simulated one (docs/guide/robustness.md).

A :class:`World` is drawn from a seed and applied in two parts, both in memory:

- :meth:`World.apply_model` builds a changed :class:`~evohum.physics.model.Model`: link masses
  (and inertias, scaled alike) and centres of mass in the URDF text; the floor's
  friction, the pd servos' gains and the standby pose in the companion. The engines
  take a model at construction, so a world is simply an engine built from that model
  (it settles in the changed standby pose, as every episode's start).
- :meth:`World.apply_references` changes the references the genome's nominal decoding
  gives: the slot boundaries moved in time (timing jitter), and every joint offset by
  its start-pose error, held through the episode as a joint's zero offset would be.

The kinds, with their full ranges (:data:`RANGES`):

    mass      each link's mass and inertia x U(1 - 10 %, 1 + 10 %)
    com       each link's centre of mass moved by U(-1, 1) cm along each axis
    friction  the floor's friction coefficient U(0.5, 1.2)  (the model's: 0.8)
    gains     each joint's kp and kd x U(1 - 30 %, 1 + 30 %)  (pd servos only)
    start     each joint's standby angle, and its references, + U(-1, 1) deg
    timing    each slot boundary of the references moved by U(-10 %, 10 %) of a slot

and one kind outside the default set (:data:`EXTRA_KINDS`), asked for by name:

    contact   ODE's contact softness: CFM x 10^U(-1, 1), ERP x U(1 - 50 %, 1 + 50 %)
              (the ODE engine's physics; MuJoCo's contacts have no such setting)

    prop      each scene prop (a task's ball): mass x U(1 - 10 %, 1 + 10 %), friction
              x U(1 - 30 %, 1 + 30 %), rolling friction x U(1 - 50 %, 1 + 50 %), and
              its start moved by U(-1, 1) cm along x and y (a task without props: none)
    armature  the MuJoCo engine's joint armature under the capped servos x 10^U(-0.5, 0.5)
              (0.003-0.03 kg m^2 about its 0.01: the HOAP-1's rotor inertia is not known;
              it acts in worlds MuJoCo simulates, ODE's joints have none)

A contact change reproduces how some evolved bests fail in MuJoCo, whose contacts are
soft (docs/guide/robustness.md), so a robust run may train against it
(``robust_perturb``) and keep MuJoCo as the held-out check. The extra kinds are drawn
after every default kind, in the order above, so the default kinds' values of a seed
are the same with or without them. The robustness report perturbs the props of a task
that has them unless told otherwise (:func:`default_kinds`).

A world has a *size* per kind, u in [0, 1], drawn uniformly (``full_range=False``) or
1 (``full_range=True``): that kind's values are drawn within u times the full range,
so the report can plot fitness against each perturbation's size. Friction has no
size: its coefficient is drawn over the whole range in every world.

Worlds are drawn from numpy's SeedSequence of a list of integers (:func:`draw`), every
kind in a fixed order whether it is used or not, so a world restricted to some kinds
holds the same values for them as the full world of the same seed.
"""

from __future__ import annotations

import hashlib
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Sequence

import numpy as np

from evohum.physics.model import Model
from evohum.encoding import genome_key

if TYPE_CHECKING:
    from evohum.physics.config import PhysicsConfig
    from evohum.physics.scenario import Scenario
    from evohum.physics.spec import EpisodeSpec

__all__ = ["KINDS", "EXTRA_KINDS", "ALL_KINDS", "RANGES", "UNITS", "World", "draw", "default_kinds", "genome_seed",
           "strata", "robust_worlds"]

#: The kinds a report and a robust run perturb unless told otherwise.
KINDS = ("mass", "com", "friction", "gains", "start", "timing")
#: Kinds only used when named (``--perturb``, ``robust_perturb``).
EXTRA_KINDS = ("contact", "prop", "armature")
ALL_KINDS = KINDS + EXTRA_KINDS

#: The full range of every kind (docs/guide/robustness.md).
RANGES = {
    "mass": 0.10,               # relative change of each link's mass (and inertia)
    "com": 0.01,                # m, each axis of each link's centre of mass
    "friction": (0.5, 1.2),     # the floor's friction coefficient
    "gains": 0.30,              # relative change of each joint's kp and kd (pd servos)
    "start": math.radians(1.0),  # rad, each joint's start pose (and zero) offset
    "timing": 0.10,             # slots, each slot boundary of the references
    "contact": 1.0,             # decades of ODE's contact CFM (ERP: +- 50 % of it at full range)
    "prop": 0.01,               # m, each prop's start along x and y (its mass, friction: PROP_RANGES)
    "armature": 0.5,            # decades of the MuJoCo engine's joint armature (the capped servos')
}
#: The relative ranges of a prop's mass, friction and rolling friction at a world's full range.
PROP_RANGES = {"mass": 0.10, "friction": 0.30, "rolling_friction": 0.50}
CONTACT_ERP_RANGE = 0.5  # relative change of the contact ERP at the full range

#: How the report shows each kind's size: (label, unit, factor from the world's size).
UNITS = {
    "mass": ("link masses", "± %", 100 * RANGES["mass"]),
    "com": ("centres of mass", "± cm", 100 * RANGES["com"]),
    "friction": ("floor friction", "μ", 1.0),
    "gains": ("servo gains", "± %", 100 * RANGES["gains"]),
    "start": ("start pose", "± deg", 1.0),
    "timing": ("reference timing", "± % of a slot", 100 * RANGES["timing"]),
    "contact": ("contact softness", "± decades of CFM", RANGES["contact"]),
    "prop": ("props (mass ± 10 %, friction ± 30 %, start)", "± cm", 100 * RANGES["prop"]),
    "armature": ("MuJoCo joint armature", "± decades", RANGES["armature"]),
}


def default_kinds(spec: "EpisodeSpec") -> tuple[str, ...]:
    """What a report perturbs unless told: :data:`KINDS`, and ``"prop"`` when the
    episode has props."""
    return KINDS + (("prop",) if spec.props else ())


@dataclass(frozen=True)
class World:
    """One perturbed world. Each field is None when its kind is not perturbed.

    seed: the integers it was drawn from. size: per kind, the share of the full range
    its values were drawn within (friction: the coefficient). mass_scale: per link.
    com_shift: per link, (dx, dy, dz) m in the link's inertial frame. mu: the floor's
    friction. kp_scale, kd_scale: per joint. start_offset: per joint, rad.
    timing: per inner slot boundary (n_slots - 1 of them), its shift in s.
    contact_cfm_scale, contact_erp_scale: factors on the physics' contact CFM and ERP.
    prop_change: per scene prop, (mass, friction, rolling friction) factors and its
    start's (dx, dy) m. armature_scale: a factor on the physics' ``armature``.
    engine: the physics engine the world runs in (None: the nominal's); a world with an
    engine and nothing perturbed (:meth:`World.in_engine`) is the nominal world in that engine."""

    seed: tuple[int, ...]
    size: tuple[tuple[str, float], ...]
    mass_scale: tuple[float, ...] | None = None
    com_shift: tuple[tuple[float, float, float], ...] | None = None
    mu: float | None = None
    kp_scale: tuple[float, ...] | None = None
    kd_scale: tuple[float, ...] | None = None
    start_offset: tuple[float, ...] | None = None
    timing: tuple[float, ...] | None = None
    contact_cfm_scale: float | None = None
    contact_erp_scale: float | None = None
    prop_change: tuple[tuple[float, float, float, float, float], ...] | None = None
    armature_scale: float | None = None
    engine: str | None = None

    @classmethod
    def in_engine(cls, engine: str) -> "World":
        """The nominal world, run in ``engine`` (``"ode"`` or ``"mujoco"``)."""
        from evohum.physics.config import ENGINES

        if engine not in ENGINES:
            raise ValueError(f"unknown physics engine {engine!r}; known: {', '.join(ENGINES)}")
        return cls(seed=(), size=(), engine=engine)

    @property
    def only_engine(self) -> bool:
        """True for :meth:`World.in_engine`'s worlds: another engine, nothing perturbed."""
        return self.engine is not None and not self.size and all(
            getattr(self, f) is None for f in self.__dataclass_fields__ if f not in ("seed", "size", "engine"))

    @property
    def kinds(self) -> tuple[str, ...]:
        return tuple(k for k, _ in self.size)

    def sizes(self) -> dict[str, float]:
        """Per perturbed kind, its size in the report's units (:data:`UNITS`): the
        bound its values were drawn within (friction: the coefficient)."""
        return {k: float(u) * UNITS[k][2] for k, u in self.size}

    def to_json(self) -> dict:
        out = {"seed": list(self.seed), "sizes": {k: round(v, 6) for k, v in self.sizes().items()}}
        return out if self.engine is None else {**out, "engine": self.engine}

    # -- the model -----------------------------------------------------------------------
    def apply_model(self, model: Model) -> Model:
        """The model of this world, built in memory (the nominal one when nothing of it
        changes)."""
        urdf = model.urdf_text
        if self.mass_scale is not None or self.com_shift is not None:
            urdf = _perturbed_urdf(model, self.mass_scale, self.com_shift)
        companion = model.companion
        if self.mu is not None:
            companion.setdefault("contact", {})["mu"] = float(self.mu)
        if self.kp_scale is not None:
            companion.setdefault("servo", {})["overrides"] = {
                j: {"kp": float(model.kp[i] * self.kp_scale[i]), "kd": float(model.kd[i] * self.kd_scale[i])}
                for i, j in enumerate(model.joint_names)}
        if self.start_offset is not None:
            companion["standby_pose"] = {j: float(q) for j, q in zip(model.joint_names, self._offset(model.standby, model))}
        if urdf is model.urdf_text and companion == model.companion:
            return model
        return Model(model.urdf_path, companion, urdf_text=urdf, name=model.name)

    def _offset(self, q: np.ndarray, model: Model) -> np.ndarray:
        """Angles ``(..., n_joints)`` plus the start offset, kept in the joints' ranges."""
        return np.clip(q + np.asarray(self.start_offset), model.lower, model.upper)

    # -- the physics ---------------------------------------------------------------------
    def apply_physics(self, physics: "PhysicsConfig") -> "PhysicsConfig":
        """The physics of this world: the contact softness and the MuJoCo armature changed
        (the nominal physics when neither is perturbed), in the world's engine if it has one."""
        if self.engine is not None and self.engine != physics.engine:
            physics = replace(physics, engine=self.engine)
        if self.armature_scale is not None:
            physics = replace(physics, armature=float(physics.armature * self.armature_scale))
        if self.contact_cfm_scale is None:
            return physics
        return replace(physics, contact_cfm=float(physics.contact_cfm * self.contact_cfm_scale),
                       contact_erp=float(min(1.0, physics.contact_erp * self.contact_erp_scale)))

    # -- the scene -----------------------------------------------------------------------
    def apply_spec(self, spec: "EpisodeSpec") -> "EpisodeSpec":
        """The episode of this world: its props' masses, friction and starts changed
        (the nominal spec when they are not perturbed)."""
        if self.prop_change is None or not spec.props:
            return spec
        props = tuple(replace(p.moved(dx, dy), mass=p.mass * m, friction=p.friction * f,
                              rolling_friction=p.rolling_friction * r)
                      for p, (m, f, r, dx, dy) in zip(spec.props, self.prop_change))
        return replace(spec, props=props)

    # -- the references ------------------------------------------------------------------
    def apply_references(self, refs: np.ndarray, scenario: "Scenario") -> np.ndarray:
        """The nominal references ``(steps, n_joints)`` of ``scenario`` (the nominal one)
        as this world plays them: the motion's slot boundaries moved in time, then the
        start offset added. Rows after the motion (a hold) stay the motion's last row
        (plus the offset)."""
        refs = np.asarray(refs, dtype=float)
        if self.timing is not None:
            refs = _warp(refs, self.timing, scenario.spec, scenario.dt)
        if self.start_offset is not None:
            refs = self._offset(refs, scenario.model)
        return refs

    def apply(self, scenario: "Scenario") -> "Scenario":
        """The scenario of this world: its model, episode (props) and physics changed as
        the world says (the nominal scenario when nothing changes)."""
        model, spec, physics = (self.apply_model(scenario.model), self.apply_spec(scenario.spec),
                                self.apply_physics(scenario.physics))
        if model is scenario.model and spec is scenario.spec and physics is scenario.physics:
            return scenario
        return scenario.replace(model=model, spec=spec, physics=physics)


def _perturbed_urdf(model: Model, mass_scale, com_shift) -> str:
    root = ET.fromstring(model.urdf_text)
    index = {name: i for i, name in enumerate(model.link_names)}
    for link in root.iter("link"):
        i = index.get(link.get("name"))
        inertial = link.find("inertial")
        if i is None or inertial is None:
            continue
        if mass_scale is not None:
            s = float(mass_scale[i])
            mass = inertial.find("mass")
            mass.set("value", repr(float(mass.get("value")) * s))
            inertia = inertial.find("inertia")
            if inertia is not None:
                for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"):
                    if inertia.get(key) is not None:
                        inertia.set(key, repr(float(inertia.get(key)) * s))
        if com_shift is not None:
            origin = inertial.find("origin")
            if origin is None:
                origin = ET.SubElement(inertial, "origin", {"xyz": "0 0 0", "rpy": "0 0 0"})
            xyz = np.array([float(v) for v in origin.get("xyz", "0 0 0").split()])
            origin.set("xyz", " ".join(repr(float(v)) for v in xyz + np.asarray(com_shift[i])))
    return ET.tostring(root, encoding="unicode")


def _warp(refs: np.ndarray, shifts: Sequence[float], spec: "EpisodeSpec", dt: float) -> np.ndarray:
    """Resample the motion (in steps of ``dt`` s) so that its event at slot boundary k
    (time k * slot) happens at k * slot + shifts[k - 1]; the start and the end of the
    motion stay put."""
    n_motion = spec.n_slots * spec.steps_per_slot
    if n_motion < 2 or len(refs) < n_motion:
        return refs
    slot = spec.steps_per_slot * dt
    nominal = np.arange(spec.n_slots + 1) * slot
    actual = nominal.copy()
    actual[1:-1] += np.asarray(shifts)
    t = np.arange(n_motion) * dt
    source = np.interp(t, actual, nominal) / dt            # fractional nominal step of each actual step
    source = np.clip(source, 0.0, n_motion - 1)
    lo = np.minimum(np.floor(source).astype(int), n_motion - 2)
    frac = (source - lo)[:, None]
    out = refs.copy()
    # a + (b - a) f is exactly a where a joint does not move (a held joint stays welded)
    out[:n_motion] = refs[lo] + (refs[lo + 1] - refs[lo]) * frac
    return out


def draw(seed: Sequence[int], model: Model, spec: "EpisodeSpec", physics: "PhysicsConfig",
         kinds: Sequence[str] = KINDS, *, full_range: bool = False,
         strata: dict[str, float] | None = None) -> World:
    """The world of ``seed`` (a list of non-negative integers) for this model and episode
    layout. ``kinds``: the kinds it perturbs (the others hold their nominal values; gains
    only with pd servos). ``full_range``: every kind at its full range (size 1).
    ``strata``: per kind, a quantile in [0, 1) that sets its size instead of the seed's
    draw (friction: the coefficient's place in its range), as stratified worlds do
    (:func:`robust_worlds`); every other value is the seed's, as without it."""
    if full_range and strata is not None:
        raise ValueError("a world is drawn either at the full range or from strata, not both")
    unknown = [k for k in kinds if k not in ALL_KINDS]
    if unknown:
        import difflib

        close = difflib.get_close_matches(unknown[0], ALL_KINDS, n=1)
        raise ValueError(f"unknown perturbation {unknown[0]!r}" + (f"; did you mean {close[0]!r}?" if close
                                                                  else f"; known: {', '.join(ALL_KINDS)}"))
    seed = tuple(int(s) for s in seed)
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    n_links, n_joints = len(model.link_names), len(model.joint_names)
    n_bounds = max(0, spec.n_slots - 1)
    sizes = rng.random(len(KINDS))  # drawn in every case, so that the values below do not depend on full_range
    u = dict(zip(KINDS, np.ones(len(KINDS)) if full_range else sizes))
    strata = dict(strata or {})
    bad = {k: q for k, q in strata.items() if k not in ALL_KINDS or not 0.0 <= q < 1.0}
    if bad:
        raise ValueError(f"strata should map perturbation kinds to quantiles in [0, 1), got {bad}")
    u.update({k: float(q) for k, q in strata.items() if k in KINDS and k != "friction"})
    values = {
        "mass": 1.0 + u["mass"] * RANGES["mass"] * rng.uniform(-1, 1, n_links),
        "com": u["com"] * RANGES["com"] * rng.uniform(-1, 1, (n_links, 3)),
        "friction": rng.uniform(*RANGES["friction"]),
        "gains": 1.0 + u["gains"] * RANGES["gains"] * rng.uniform(-1, 1, (2, n_joints)),
        "start": u["start"] * RANGES["start"] * rng.uniform(-1, 1, n_joints),
        "timing": u["timing"] * RANGES["timing"] * spec.steps_per_slot * physics.dt * rng.uniform(-1, 1, n_bounds),
    }
    if "friction" in strata:  # its place in the range, instead of the seed's draw above
        lo, hi = RANGES["friction"]
        values["friction"] = lo + strata["friction"] * (hi - lo)
    # The extra kinds draw after every default one: a default kind's values do not
    # depend on whether an extra kind is asked for.
    u["contact"] = 1.0 if full_range else strata.get("contact", float(rng.random()))
    values["contact"] = (10.0 ** (u["contact"] * RANGES["contact"] * rng.uniform(-1, 1)),
                         1.0 + u["contact"] * CONTACT_ERP_RANGE * rng.uniform(-1, 1))
    u["prop"] = 1.0 if full_range else strata.get("prop", float(rng.random()))
    n_props = len(spec.props)
    factors = 1.0 + u["prop"] * np.array([PROP_RANGES[k] for k in ("mass", "friction", "rolling_friction")]) \
        * rng.uniform(-1, 1, (n_props, 3))
    values["prop"] = np.concatenate([factors, u["prop"] * RANGES["prop"] * rng.uniform(-1, 1, (n_props, 2))], axis=1)
    u["armature"] = 1.0 if full_range else strata.get("armature", float(rng.random()))
    values["armature"] = 10.0 ** (u["armature"] * RANGES["armature"] * rng.uniform(-1, 1))
    use = [k for k in ALL_KINDS if k in kinds and not (k == "gains" and physics.servo != "pd")
           and not (k == "prop" and not n_props)]
    size = tuple((k, float(values["friction"]) if k == "friction" else float(u[k])) for k in use)

    def tup(a):
        return tuple(tuple(float(x) for x in row) for row in a) if np.ndim(a) == 2 else tuple(float(x) for x in a)

    return World(
        seed=seed, size=size,
        mass_scale=tup(values["mass"]) if "mass" in use else None,
        com_shift=tup(values["com"]) if "com" in use else None,
        mu=float(values["friction"]) if "friction" in use else None,
        kp_scale=tup(values["gains"][0]) if "gains" in use else None,
        kd_scale=tup(values["gains"][1]) if "gains" in use else None,
        start_offset=tup(values["start"]) if "start" in use else None,
        timing=tup(values["timing"]) if "timing" in use else None,
        contact_cfm_scale=float(values["contact"][0]) if "contact" in use else None,
        contact_erp_scale=float(values["contact"][1]) if "contact" in use else None,
        prop_change=tuple(tuple(float(x) for x in row) for row in values["prop"]) if "prop" in use else None,
        armature_scale=float(values["armature"]) if "armature" in use else None,
    )


def genome_seed(genome) -> list[int]:
    """Four 32-bit words of the hash of a genome's identity (equal up to gene order)."""
    digest = hashlib.sha256(genome_key(genome)).digest()
    return [int.from_bytes(digest[i:i + 4], "little") for i in range(0, 16, 4)]


#: the second word of a run's common worlds (``robust_draw = "run"``): it keeps them
#: apart from the robustness report's worlds, drawn from ``[seed, k]``
RUN_WORLDS_TAG = 0x52554E  # "RUN"
#: the second word of the strata of stratified common worlds (``robust_draw = "stratified"``)
STRATA_TAG = 0x535452  # "STR"


def strata(run_seed: int, count: int) -> list[dict[str, float]]:
    """Per world, per kind, the quantile of stratified worlds (Latin hypercube
    sampling): for each kind, the ``count`` worlds fall one in each of ``count`` equal
    strata of its size (friction: of its range), in an order and at a place within the
    stratum drawn from the run's seed, so that a few worlds still cover each range."""
    rng = np.random.default_rng(np.random.SeedSequence([int(run_seed) & 0xFFFFFFFF, STRATA_TAG]))
    columns = {k: (rng.permutation(count) + rng.random(count)) / count for k in ALL_KINDS}
    return [{k: float(min(q[i], np.nextafter(1.0, 0.0))) for k, q in columns.items()} for i in range(count)]


def robust_worlds(run_seed: int, genome, count: int, model: Model, spec: "EpisodeSpec",
                  physics: "PhysicsConfig", kinds: Sequence[str] = KINDS, common: bool = False,
                  stratified: bool = False) -> list[World]:
    """The ``count`` worlds a robust run scores a genome in: drawn from the run's seed
    and the genome alone, so a genome meets the same worlds in any batch, worker or
    resumed run. ``kinds``: what they perturb (the task option ``robust_perturb``).
    ``common`` (``robust_draw = "run"``): the same worlds for every genome of the run,
    drawn from the run's seed alone (common random numbers: a genome cannot win by
    meeting easy worlds; the report's worlds are never among them). ``stratified``
    (``robust_draw = "stratified"``): common worlds whose sizes and friction are
    stratified (:func:`strata`); their other values are the common worlds'."""
    seed = int(run_seed) & 0xFFFFFFFF
    common = common or stratified
    base = [seed, RUN_WORLDS_TAG] if common else [seed, *genome_seed(genome)]
    layers = strata(seed, count) if stratified else [None] * count
    return [draw(base + [k], model, spec, physics, kinds, strata=layers[k]) for k in range(count)]
