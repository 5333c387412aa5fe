"""The MuJoCo engine: the same URDF, references, servo mode, dt and fall criteria as
the ODE engine, in MuJoCo (``pip install 'evohum[mujoco]'``). docs/guide/engines.md says
what is the same and what differs (MuJoCo's soft contacts, the high-gain joints as
stiff actuators under its ``discrete`` integrator).

The model (:func:`mujoco_model`): MuJoCo's own URDF import of the model's URDF text,
a free joint at the root, a floor plane, the model's friction on every geom (MuJoCo
takes the larger of two geoms' coefficients), self-collision only between links at
least ``self_collision_min_hops`` joints apart (as in ODE), and one actuator per joint:

- ``pd``: a position servo with the model's kp and kd, clamped to the joint's effort
  (force = clamp(kp (ref - q) - kd dq)), under ``implicitfast``;
- ``high_gain``: a position actuator of ``MUJOCO_HIGH_GAIN_KP`` without damping, force
  limits or armature, under MuJoCo's ``discrete`` integrator (MuJoCo >= 3.13), which
  treats its stiffness implicitly; docs/research/benchmark-history.md ("MuJoCo beside the high-gain mode")
  measured the candidates. Both use the Newton solver.
- ``high_gain`` with ``high_gain_effort_limit`` (the v3 servos): a compliant position
  servo capped at the joint's effort (``MUJOCO_CAPPED_KP``, ``MUJOCO_CAPPED_KV`` on the
  error's rate, the reference's speed fed forward) on a joint with the armature
  ``MUJOCO_CAPPED_ARMATURE``, under ``implicitfast``. A stiff clamped actuator is not
  possible: when its force sits at the limit MuJoCo drops the implicit damping and the
  robot blows up (shared measurements: docs/guide/engines.md). With
  ``high_gain_velocity_limit`` the reference's speed is capped at the joint's velocity
  limit; the joint's own speed while it catches up is bounded by its servo, not capped.

Every episode starts from the state the robot settles into in MuJoCo itself, the way
evohum's core settles: placed in standby with its lowest box corner ``drop_height``
above the floor, at rest, then standing ``settle_time`` with its standby references.
"""

from __future__ import annotations

import time

import numpy as np

from evohum import _core
from evohum.physics.config import PhysicsConfig
from evohum.physics.engines.errors import EngineUnavailable
from evohum.physics.geometry import box_world_vertices
from evohum.physics.model import Model
from evohum.physics.scenario import Scenario, scaled_efforts
from evohum.physics.spec import BatchResult, resolve_geoms

__all__ = ["MUJOCO_HIGH_GAIN_KP", "MUJOCO_HIGH_GAIN", "MUJOCO_CAPPED_KP", "MUJOCO_CAPPED_KV", "MUJOCO_CAPPED_ARMATURE",
           "MUJOCO_CAPPED", "import_mujoco", "mujoco_model", "MujocoEngine"]

# MuJoCo's counterpart of high-gain joints (measured in docs/research/benchmark-history.md, "MuJoCo beside the
# high-gain mode"): position actuators this stiff, no damping, under MuJoCo's `discrete`
# integrator, which solves the step in the metric M + h D + h^2 K, so that the actuators'
# stiffness is implicit, joined with the contacts in one solve, and stable at any gain.
MUJOCO_HIGH_GAIN_KP = 1e7  # N m/rad: tracks a random handstand genome within 1e-6 rad at 1 and 5 ms
MUJOCO_HIGH_GAIN = f"position actuators, kp {MUJOCO_HIGH_GAIN_KP:g} N m/rad, kv 0, no force limits, armature 0"
# MuJoCo's counterpart of the v3 servos (docs/guide/engines.md, "The v3 servos"): kp and kv
# that track the 0.27 rad/s references within a few mrad and, capped at the efforts, keep
# the shipped limbo's posture (MuJoCo Menagerie's small servo humanoids use kp 18-56 with
# armature 0.012-0.045 kg m^2; these are stiffer, to stay near ODE's exact high-gain joints).
MUJOCO_CAPPED_KP = 1000.0  # N m/rad
MUJOCO_CAPPED_KV = 10.0  # N m s/rad, on (reference speed - joint speed)
# kg m^2: the reflected rotor inertia added to every joint (the physics setting
# ``armature``'s default, which the robustness kind "armature" perturbs). The HOAP-1's
# rotor inertia and gear ratios are not known (models/README.md); 0.01 is within the
# 0.005-0.045 range that held the capped limbo (shared measurements) and of the small
# servos Menagerie models.
MUJOCO_CAPPED_ARMATURE = 0.01
MUJOCO_CAPPED = (f"position servos capped at the efforts, kp {MUJOCO_CAPPED_KP:g} N m/rad, kv {MUJOCO_CAPPED_KV:g} "
                 f"N m s/rad with the reference's speed fed forward, armature {MUJOCO_CAPPED_ARMATURE:g} kg m^2")
FLOOR = "floor"


def import_mujoco(servo: str | None = None):
    """The mujoco module, or :class:`EngineUnavailable` saying what to install (the
    high-gain servos need MuJoCo >= 3.13, for its discrete integrator)."""
    try:
        import mujoco
    except ImportError as e:
        raise EngineUnavailable("physics engine 'mujoco' needs the mujoco package, which is not installed: "
                                "pip install 'evohum[mujoco]'") from e
    if servo == "high_gain" and not hasattr(mujoco.mjtIntegrator, "mjINT_DISCRETE"):
        raise EngineUnavailable(f"physics engine 'mujoco' with high_gain servos needs MuJoCo >= 3.13 (its discrete "
                                f"integrator), found {mujoco.__version__}: pip install 'evohum[mujoco]'")
    return mujoco


def _tree_hops(model: Model) -> np.ndarray:
    """(n_links, n_links): joints on the tree path between two links."""
    parents = np.asarray(model.core.link_parents)
    chains = []
    for link in range(len(parents)):
        chain = [link]
        while parents[chain[-1]] >= 0:
            chain.append(int(parents[chain[-1]]))
        chains.append(chain)
    n = len(parents)
    hops = np.zeros((n, n), dtype=int)
    for a in range(n):
        for b in range(n):
            common = next(x for x in chains[a] if x in chains[b])
            hops[a, b] = chains[a].index(common) + chains[b].index(common)
    return hops


def _add_actuators(mj, spec, model: Model, physics: PhysicsConfig, efforts: np.ndarray) -> None:
    """One actuator per joint, for the servo the physics names (the module's docstring);
    ``efforts`` (n_joints,) N m, as scaled (:func:`~evohum.physics.scenario.scaled_efforts`)."""
    capped = physics.servo == "high_gain" and physics.high_gain_effort_limit
    if capped:
        for i, name in enumerate(model.joint_names):
            joint = spec.joint(name)
            joint.actfrclimited = mj.mjtLimited.mjLIMITED_FALSE
            joint.armature = physics.armature  # MUJOCO_CAPPED_ARMATURE unless a world perturbs it
            effort = float(efforts[i])
            actuator = spec.add_actuator(name=name, target=name, trntype=mj.mjtTrn.mjTRN_JOINT)
            actuator.set_to_position(kp=MUJOCO_CAPPED_KP, kv=MUJOCO_CAPPED_KV)
            actuator.ctrllimited = mj.mjtLimited.mjLIMITED_FALSE
            actuator.forcelimited = mj.mjtLimited.mjLIMITED_TRUE
            actuator.forcerange = [-effort, effort]
            spec.add_sensor(name=f"force/{name}", type=mj.mjtSensor.mjSENS_ACTUATORFRC,
                            objtype=mj.mjtObj.mjOBJ_ACTUATOR, objname=name)
    elif physics.servo == "high_gain":
        spec.option.integrator = mj.mjtIntegrator.mjINT_DISCRETE
        for name in model.joint_names:
            joint = spec.joint(name)
            joint.actfrclimited = mj.mjtLimited.mjLIMITED_FALSE  # the URDF's effort: torques are outputs here
            joint.armature = 0.0
            actuator = spec.add_actuator(name=name, target=name, trntype=mj.mjtTrn.mjTRN_JOINT)
            actuator.set_to_position(kp=MUJOCO_HIGH_GAIN_KP, kv=0.0)
            actuator.ctrllimited = mj.mjtLimited.mjLIMITED_FALSE
            actuator.forcelimited = mj.mjtLimited.mjLIMITED_FALSE
    else:
        for i, name in enumerate(model.joint_names):
            spec.add_actuator(
                name=name, target=name, trntype=mj.mjtTrn.mjTRN_JOINT,
                gainprm=[model.kp[i]] + [0] * 9, biasprm=[0, -model.kp[i], -model.kd[i]] + [0] * 7,
                biastype=mj.mjtBias.mjBIAS_AFFINE, forcelimited=True,
                forcerange=[-efforts[i], efforts[i]],
                ctrllimited=False,
            )


def _prop_solref_dampratio(restitution: float) -> float:
    """The contact damping ratio whose soft-contact spring returns ``restitution`` of the
    approach speed: e = exp(-zeta pi / sqrt(1 - zeta^2)); e = 0 is MuJoCo's critical
    damping (1)."""
    if restitution <= 0:
        return 1.0
    log_e = np.log(restitution)
    return float(-log_e / np.sqrt(np.pi ** 2 + log_e ** 2))


def _add_props(mj, spec, model: Model, physics: PhysicsConfig, props) -> None:
    """Each prop a body of its own with a free joint and one geom, named ``prop/<name>``.

    Its contacts take its surface (``priority`` 1): its friction, its rolling friction
    (condim 6: sliding, torsional 0, rolling) and a soft-contact damping ratio that
    returns its restitution; with ``points`` the engine watches each robot link's
    contacts with it."""
    for p in props:
        body = spec.worldbody.add_body(name=f"prop/{p.name}", pos=list(p.position))
        body.add_freejoint(name=f"prop/{p.name}")
        geom = body.add_geom(name=f"prop/{p.name}")
        if p.shape == "sphere":
            geom.type, geom.size = mj.mjtGeom.mjGEOM_SPHERE, [p.radius, 0, 0]
        else:
            geom.type, geom.size = mj.mjtGeom.mjGEOM_BOX, [x / 2 for x in p.size]
        geom.mass = p.mass
        geom.priority = 1
        geom.condim = 6 if p.rolling_friction > 0 else 3
        geom.friction = [p.friction, 0.0, p.rolling_friction]
        geom.solref = [max(0.02, 2 * physics.dt), _prop_solref_dampratio(p.restitution)]


def mujoco_model(model: Model, physics: PhysicsConfig, points=None, clearance_geoms=(), props=()):
    """The model in MuJoCo, as the module's docstring describes: ``(MjModel, MjSpec)``.

    Geoms are named ``link/box`` as evohum names them. With ``points`` (a list of
    :class:`~evohum.physics.model.ReferencePoint`) the model also carries the sensors the
    engine reads every step: each point's world position, the torso's z axis, and per
    geom the contacts it has with the floor. ``clearance_geoms`` (geom names): for each,
    its position and its three axes in the world frame, from which the engine computes
    the geom's lowest point (the fall clearance)."""
    mj = import_mujoco(physics.servo)
    if physics.high_gain_velocity_limit and not physics.high_gain_effort_limit:
        # The speed cap rides on the capped servo; MuJoCo's stiff uncapped actuator has no
        # counterpart of a speed-limited but torque-unlimited motor.
        raise EngineUnavailable("physics high_gain_velocity_limit without high_gain_effort_limit is not implemented "
                                "in the mujoco engine; use engine 'ode'")
    spec = mj.MjSpec.from_string(model.urdf_text)
    spec.option.timestep = physics.dt
    spec.option.gravity = [0.0, 0.0, -physics.gravity]
    spec.option.integrator = mj.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.solver = mj.mjtSolver.mjSOL_NEWTON
    root = spec.body(model.link_names[0])
    root.add_freejoint()
    friction = [model.mu, 0.005, 0.0001]  # condim 3: only the sliding coefficient acts
    spec.worldbody.add_geom(name=FLOOR, type=mj.mjtGeom.mjGEOM_PLANE, size=[5, 5, 0.1], friction=friction)
    # evohum's names for the collision boxes: MuJoCo keeps a link's collisions in order.
    boxes: dict[str, list] = {}
    for b in model.boxes:
        boxes.setdefault(b.link, []).append(b)
    for link in model.link_names:
        geoms = [g for g in spec.body(link).geoms if g.type == mj.mjtGeom.mjGEOM_BOX]
        if len(geoms) != len(boxes.get(link, [])):
            raise ValueError(f"MuJoCo's import of {model.name} gives link {link!r} {len(geoms)} boxes, evohum "
                             f"{len(boxes.get(link, []))}: only box collisions are supported")
        for g, b in zip(geoms, boxes.get(link, [])):
            g.name = f"{link}/{b.name}"
            g.friction = friction
    hops = _tree_hops(model)
    for a in range(len(model.link_names)):
        for b in range(a + 1, len(model.link_names)):
            if physics.self_collision_min_hops <= 0 or hops[a, b] < physics.self_collision_min_hops:
                spec.add_exclude(bodyname1=model.link_names[a], bodyname2=model.link_names[b])
    _add_actuators(mj, spec, model, physics, scaled_efforts(model, physics))
    _add_props(mj, spec, model, physics, props)
    if points is not None:
        for p in points:
            site = spec.body(p.link).add_site(name=f"point/{p.name}", pos=list(p.xyz))
            spec.add_sensor(name=f"point/{p.name}", type=mj.mjtSensor.mjSENS_FRAMEPOS,
                            objtype=mj.mjtObj.mjOBJ_SITE, objname=site.name)
        spec.add_sensor(name="torso_up", type=mj.mjtSensor.mjSENS_FRAMEZAXIS, objtype=mj.mjtObj.mjOBJ_XBODY,
                        objname=model.link_names[0])
        for link in model.link_names:  # each link's centre of mass (its inertial frame)
            spec.add_sensor(name=f"com/{link}", type=mj.mjtSensor.mjSENS_FRAMEPOS, objtype=mj.mjtObj.mjOBJ_BODY,
                            objname=link)
        found = 1 << int(mj.mjtConDataField.mjCONDATA_FOUND)
        for b in model.boxes:
            spec.add_sensor(name=f"floor/{b.link}/{b.name}", type=mj.mjtSensor.mjSENS_CONTACT,
                            objtype=mj.mjtObj.mjOBJ_GEOM, objname=f"{b.link}/{b.name}",
                            reftype=mj.mjtObj.mjOBJ_GEOM, refname=FLOOR, intprm=[found, 0, 1])
        for p in props:  # which link touches the prop
            for link in model.link_names:
                spec.add_sensor(name=f"touch/{p.name}/{link}", type=mj.mjtSensor.mjSENS_CONTACT,
                                objtype=mj.mjtObj.mjOBJ_GEOM, objname=f"prop/{p.name}",
                                reftype=mj.mjtObj.mjOBJ_BODY, refname=link, intprm=[found, 0, 1])
    for name in clearance_geoms:
        for kind, sensor in (("pos", mj.mjtSensor.mjSENS_FRAMEPOS), ("xaxis", mj.mjtSensor.mjSENS_FRAMEXAXIS),
                             ("yaxis", mj.mjtSensor.mjSENS_FRAMEYAXIS), ("zaxis", mj.mjtSensor.mjSENS_FRAMEZAXIS)):
            spec.add_sensor(name=f"{kind}/{name}", type=sensor, objtype=mj.mjtObj.mjOBJ_GEOM, objname=name)
    return spec.compile(), spec


class MujocoEngine:
    """One MjModel of the model's world, settled in standby at construction.

    Episodes are rolled out with ``mujoco.rollout`` in chunks of ``CHUNK`` steps, the
    solver's warm start carried across, so the chunking does not change the result;
    the chunk's states and sensors give every field of the :class:`BatchResult`:

    - reference points: framepos sensors at sites; a point's z range covers the start
      and the state after every step;
    - the torso tilt: the torso's z axis after every step;
    - ground contacts: per geom, the floor contacts of the step (found by that step's
      collision detection, as ODE's);
    - the fall clearance (``spec.fall_clearance`` > 0): each fall geom's lowest point
      after every step, from framepos and frame-axis sensors and its half sizes;
    - torques: ``pd``, the servo's force from the state at the step's start, clamped
      to the effort (the demand before clamping counts the over-effort steps);
      ``high_gain``, the force the implicit actuator applied over the step,
      kp (ref - q) at its end; capped (``high_gain_effort_limit``), the servo's force in
      the step, from an actuator-force sensor (within the effort: none is over it);
    - unstable: a non-finite state, a state MuJoCo reset (its time jumps), a root
      faster than ``max_speed`` (50 m/s) or a root or joint turning faster than
      ``max_angular_speed`` (500 rad/s), or a link's centre of mass above the episode's
      ``max_height`` (a robot thrown into the air); the results are then the last sane
      state.
    """

    name = "mujoco"
    CHUNK = 500
    max_speed = 50.0
    max_angular_speed = 500.0

    def __init__(self, scenario: Scenario):
        model, spec, physics, point_names = scenario.model, scenario.spec, scenario.physics, scenario.point_names
        self.scenario = scenario
        if not (spec.fall_clearance >= 0 and np.isfinite(spec.fall_clearance)):
            raise ValueError(f"fall_clearance must be finite and >= 0 (m), got {spec.fall_clearance}")
        mj = import_mujoco(physics.servo)
        self.mj = mj
        self.model, self.spec, self.physics, self.point_names = model, spec, physics, list(point_names)
        self.geom_names = [f"{b.link}/{b.name}" for b in model.boxes]
        self.fall_geoms = np.asarray(resolve_geoms(spec.fall_on_contact, self.geom_names), dtype=bool)
        # the fall clearance's geoms: the fall geoms, each watched for its lowest point
        clearance_geoms = [g for g, f in zip(self.geom_names, self.fall_geoms) if f] if spec.fall_clearance > 0 else []
        self.m, _ = mujoco_model(model, physics, [model.reference_points[p] for p in self.point_names],
                                 clearance_geoms, spec.props)
        m = self.m
        self.d = mj.MjData(m)
        self.scratch = mj.MjData(m)
        self.body = np.array([m.body(name).id for name in model.link_names])
        joints = [m.joint(name).id for name in model.joint_names]
        self.qadr = np.array([m.jnt_qposadr[j] for j in joints])
        self.vadr = np.array([m.jnt_dofadr[j] for j in joints])
        self.act = np.array([m.actuator(name).id for name in model.joint_names])
        self.kind = mj.mjtState.mjSTATE_FULLPHYSICS
        self.nstate = mj.mj_stateSize(m, self.kind)
        self.qpos0, self.qvel0 = 1, 1 + m.nq  # offsets in the state vector (time first)
        P = len(self.point_names)
        adr = {m.sensor(i).name: int(m.sensor_adr[i]) for i in range(m.nsensor)}
        self.point_adr = np.array([[adr[f"point/{p}"] + k for k in range(3)] for p in self.point_names], dtype=int).reshape(P, 3)
        self.up_adr = adr["torso_up"] + np.arange(3)
        self.com_z_adr = np.array([adr[f"com/{link}"] + 2 for link in model.link_names])
        self.contact_adr = np.array([adr[f"floor/{g}"] for g in self.geom_names])
        # per prop: its free joint's 7 qpos (centre xyz, wxyz) and 3 linear-velocity entries
        # in the state vector, and its contact sensors, one per link in link order
        props = [m.joint(f"prop/{p.name}").id for p in spec.props]
        self.prop_qpos = np.array([self.qpos0 + m.jnt_qposadr[j] + np.arange(7) for j in props], dtype=int).reshape(-1, 7)
        self.prop_vel = np.array([self.qvel0 + m.jnt_dofadr[j] + np.arange(3) for j in props], dtype=int).reshape(-1, 3)
        self.prop_touch_adr = np.array([[adr[f"touch/{p.name}/{link}"] for link in model.link_names]
                                        for p in spec.props], dtype=int).reshape(-1, len(model.link_names))
        # per clearance geom: its centre's z, the z components of its x, y and z axes
        # (the third row of its rotation), and its half sizes
        self.clearance_adr = np.array([[adr[f"pos/{g}"] + 2, adr[f"xaxis/{g}"] + 2, adr[f"yaxis/{g}"] + 2,
                                        adr[f"zaxis/{g}"] + 2] for g in clearance_geoms], dtype=int).reshape(-1, 4)
        self.clearance_half = np.array([m.geom_size[m.geom(g).id] for g in clearance_geoms]).reshape(-1, 3)
        self.kp, self.kd = (np.asarray(a, dtype=float) for a in (model.kp, model.kd))
        self.effort = scenario.efforts
        self.high_gain = physics.servo == "high_gain"
        self.capped = self.high_gain and physics.high_gain_effort_limit
        if self.capped:
            self.force_adr = np.array([adr[f"force/{name}"] for name in model.joint_names])
            self.velocity = np.asarray(model.velocity, dtype=float)
        self.initial_state, self.initial_warmstart = self._settle()
        self.initial_sensors = self._sensors(self.initial_state)

    # -- the settled start ---------------------------------------------------------------
    def _settle(self) -> tuple[np.ndarray, np.ndarray]:
        mj, m, d = self.mj, self.m, self.d
        standby = np.asarray(self.model.standby, dtype=float)
        frames = self.model.forward_kinematics(standby)
        lowest = box_world_vertices(frames[None], self.model.link_names, self.model.boxes)[..., 2].min()
        mj.mj_resetData(m, d)
        d.qpos[:3] = (0.0, 0.0, self.physics.drop_height - lowest)
        d.qpos[3:7] = (1.0, 0.0, 0.0, 0.0)
        d.qpos[self.qadr] = standby
        mj.mj_forward(m, d)
        state = np.empty(self.nstate)
        mj.mj_getState(m, d, state, self.kind)
        warm = np.zeros(m.nv)
        steps = int(round(self.physics.settle_time / self.physics.dt))
        if steps:
            state, warm, _ = self._rollout(state, warm, np.tile(standby, (steps, 1)))
            state = state[-1].copy()
            if not np.all(np.isfinite(state)):
                raise RuntimeError("the robot became unstable while settling in its standby pose (MuJoCo)")
        state[0] = 0.0  # episodes count their time from the settled start
        for p, qpos, vel in zip(self.spec.props, self.prop_qpos, self.prop_vel):  # at rest where placed
            state[qpos] = (*p.position, 1.0, 0.0, 0.0, 0.0)
            state[vel] = 0.0
            state[vel + 3] = 0.0  # its angular velocity follows the linear one in qvel
        return state, warm

    def _rollout(self, state: np.ndarray, warm: np.ndarray, controls: np.ndarray):
        """States and sensors after each of ``len(controls)`` steps from ``state``, and
        the solver's warm start at the end."""
        from mujoco import rollout

        ctrl = np.zeros((1, len(controls), self.m.nu))
        ctrl[0][:, self.act] = controls
        states, sensors = rollout.rollout(self.m, self.d, state[None], ctrl, initial_warmstart=warm[None])
        return states[0], self.d.qacc_warmstart.copy(), sensors[0]

    def _sensors(self, state: np.ndarray) -> np.ndarray:
        """The sensor values of a state (positions and contacts as a step from it sees them)."""
        mj = self.mj
        mj.mj_setState(self.m, self.scratch, state, self.kind)
        mj.mj_forward(self.m, self.scratch)
        return self.scratch.sensordata.copy()

    def _link_poses(self, state: np.ndarray) -> np.ndarray:
        mj = self.mj
        mj.mj_setState(self.m, self.scratch, state, self.kind)
        mj.mj_kinematics(self.m, self.scratch)
        return np.concatenate([self.scratch.xpos[self.body], self.scratch.xquat[self.body]], axis=1)

    def initial_link_poses(self) -> np.ndarray:
        return self._link_poses(self.initial_state)

    # -- episodes --------------------------------------------------------------------------
    def run_references(self, refs: np.ndarray, record_every: int = 0) -> BatchResult:
        """Episodes of reference trajectories ``(E, steps, n_joints)`` rad."""
        refs = np.asarray(refs, dtype=float)
        parts = [self._episode(refs[e], int(record_every)) for e in range(len(refs))]
        return BatchResult.concatenate(parts)

    def _capped_controls(self, refs: np.ndarray, targets: np.ndarray) -> np.ndarray:
        """The capped servos' controls ``(steps, n_joints)``: the angle each step aims at
        (``targets``, the next step's reference; with ``high_gain_velocity_limit`` never
        moving faster than the joint's speed limit), plus kv / kp times its speed, so
        that the servo's damping acts on the error's rate and not on the joint's speed."""
        if self.physics.high_gain_velocity_limit:
            step = self.velocity * self.physics.dt
            prev = np.concatenate([refs[:1], targets[:-1]])
            if np.any(np.abs(targets - prev) > step):  # evohum's references move at 0.27 rad/s: never here
                capped, at = np.empty_like(targets), refs[0].copy()
                for i in range(len(targets)):
                    at = at + np.clip(targets[i] - at, -step, step)
                    capped[i] = at
                targets = capped
        speed = np.diff(np.concatenate([refs[:1], targets]), axis=0) / self.physics.dt
        return targets + (MUJOCO_CAPPED_KV / MUJOCO_CAPPED_KP) * speed

    def _episode(self, refs: np.ndarray, every: int) -> BatchResult:
        """One function because it is the per-step loop, the hot path, whose state stays in locals."""
        wall = time.perf_counter()
        n, dt = len(refs), self.physics.dt
        # Pd aims at the reference of the step's start; high-gain reaches the next one.
        controls = refs[np.minimum(np.arange(n) + 1, n - 1)] if self.high_gain else refs
        if self.capped:
            controls = self._capped_controls(refs, controls)
        if not np.all(np.isfinite(controls)):
            i, j = np.argwhere(~np.isfinite(controls))[0]
            raise ValueError(f"reference angle of joint {self.model.joint_names[j]} at step {i} is not finite")
        D = len(self.model.joint_names)
        state, warm = self.initial_state.copy(), self.initial_warmstart.copy()
        sens0 = self.initial_sensors
        points = sens0[self.point_adr]
        min_z, max_z = points[:, 2].copy(), points[:, 2].copy()
        max_tilt = float(_core.torso_tilt(sens0[self.up_adr][2:])[0])
        peak = np.zeros(D)
        over = np.zeros(D, dtype=np.int64)
        flight = longest_flight = 0  # steps with no geom on the floor: the run in progress, the longest
        max_flight = self.scenario.max_flight_steps
        contact = np.zeros(len(self.geom_names), dtype=bool)
        steps, fell, fall_step, unstable, reason = 0, False, -1, False, ""
        K = len(self.prop_qpos)
        prop_peak = np.zeros(K)
        prop_touch_step = np.full(K, -1, dtype=np.int64)
        prop_touch_link = np.full(K, -1, dtype=np.int64)
        rec: dict[str, list] = {"time": [], "q": [], "points": [], "links": [], "torque": [], "props": []}

        def record(at_state, at_points, torque, t):
            rec["time"].append(t)
            rec["q"].append(at_state[self.qpos0 + self.qadr])
            rec["points"].append(at_points)
            rec["links"].append(self._link_poses(at_state))
            rec["torque"].append(torque)
            rec["props"].append(at_state[self.prop_qpos])

        if every:
            record(state, points, np.zeros(D), 0.0)
        while steps < n and not unstable and not (fell and self.spec.stop_at_fall):
            c = min(self.CHUNK, n - steps)
            start = state
            states, warm, sens = self._rollout(state, warm, controls[steps:steps + c])
            # Sanity: the first step whose state is not sane ends the episode before it.
            expected = (steps + 1 + np.arange(c)) * dt
            vel = states[:, self.qvel0:self.qvel0 + self.m.nv]
            sane = (np.all(np.isfinite(states), axis=1) & (np.abs(states[:, 0] - expected) < 0.5 * dt)
                    & np.all(np.abs(states[:, self.qpos0:self.qpos0 + 3]) <= 1e3, axis=1)
                    & (np.linalg.norm(vel[:, :3], axis=1) <= self.max_speed)
                    & (np.linalg.norm(vel[:, 3:6], axis=1) <= self.max_angular_speed)
                    & np.all(np.abs(vel[:, 6:]) <= self.max_angular_speed, axis=1))
            # Sensors after each step: the next step's (its positions are this step's end).
            last = self._sensors(states[-1]) if sane[-1] else np.full(self.m.nsensordata, np.nan)
            after = np.concatenate([sens[1:], last[None]])
            reason_of = "state became non-finite or exceeded the speed bounds"
            if np.isfinite(self.spec.max_height):
                top = np.where(sane, after[:, self.com_z_adr].max(axis=1), -np.inf)
                thrown = top > self.spec.max_height
                if thrown.any() and (sane.all() or np.argmax(thrown) < np.argmin(sane)):
                    reason_of = f"the robot was thrown {top[np.argmax(thrown)]:.3f} m into the air"
                sane &= ~thrown
            # The flight run after each step (0 when a geom touches the floor).
            runs = _core.flight_runs(~(sens[:, self.contact_adr] > 0).any(axis=1), flight)
            if max_flight is not None:  # a jump: unstable at the first step beyond the limit
                jumped = sane & (runs > max_flight)
                if jumped.any() and (sane.all() or np.argmax(jumped) < np.argmin(sane)):
                    reason_of = "the robot flew beyond the flight limit with nothing on the floor (a jump that only the servos' unbounded torques allow)"
                sane &= ~jumped
            if not sane.all():
                bad = int(np.argmin(sane))
                unstable = True
                reason = f"{reason_of} at step {steps + bad} (MuJoCo)"
                c = bad
                states, sens, after = states[:c], sens[:c], after[:c]
            if c == 0:
                break
            pts = after[:, self.point_adr]                       # (c, P, 3)
            tilt = _core.torso_tilt(after[:, self.up_adr[2]])
            touch = sens[:, self.contact_adr] > 0                # (c, G): contacts of each step
            q_after = states[:, self.qpos0 + self.qadr]
            ctrl = controls[steps:steps + c]
            if self.capped:  # the force the servo applied in each step, within its effort
                demand = applied = sens[:, self.force_adr]
            elif self.high_gain:
                demand = applied = MUJOCO_HIGH_GAIN_KP * (ctrl - q_after)
            else:
                before = np.concatenate([start[None], states[:-1]])
                demand = (self.kp * (ctrl - before[:, self.qpos0 + self.qadr])
                          - self.kd * before[:, self.qvel0 + self.vadr])
                applied = np.clip(demand, -self.effort, self.effort)
            lowest = np.empty((0, 0))
            if len(self.clearance_adr):  # each fall geom's lowest point after the step (the others: none)
                z = after[:, self.clearance_adr]                 # (c, fall geoms, 4)
                lowest = np.full(touch.shape, np.inf)
                lowest[:, self.fall_geoms] = z[..., 0] - np.sum(np.abs(z[..., 1:]) * self.clearance_half, axis=2)
            falls = _core.fall_mask(tilt, touch, lowest, self.fall_geoms.tolist(), float(self.spec.max_torso_tilt),
                                    float(self.spec.fall_clearance) if len(self.clearance_adr) else 0.0)
            if not fell and falls.any():
                k = int(np.argmax(falls))
                fell, fall_step = True, steps + k + 1
                if self.spec.stop_at_fall:
                    c = k + 1
            states, pts, tilt, touch, demand, applied, runs = (a[:c] for a in (states, pts, tilt, touch, demand, applied,
                                                                              runs))
            peak = np.maximum(peak, np.abs(applied).max(axis=0))
            if K:  # each prop's speed after each step, and the links touching it in each step
                prop_peak = np.maximum(prop_peak, np.linalg.norm(states[:, self.prop_vel], axis=2).max(axis=0))
                touching = sens[:c, self.prop_touch_adr] > 0                # (c, K, links)
                for k in np.flatnonzero((prop_touch_step < 0) & touching.any(axis=(0, 2))):
                    first = int(np.argmax(touching[:, k].any(axis=1)))
                    prop_touch_step[k] = steps + first + 1
                    prop_touch_link[k] = int(np.argmax(touching[first, k]))
            over += np.sum(np.abs(demand) > self.effort * (1 + 1e-9 if self.capped else 1.0), axis=0)
            min_z = np.minimum(min_z, pts[..., 2].min(axis=0))
            max_z = np.maximum(max_z, pts[..., 2].max(axis=0))
            max_tilt = max(max_tilt, float(tilt.max()))
            flight, longest_flight = int(runs[-1]), max(longest_flight, int(runs.max()))
            if every:
                for k in range(c):
                    if (steps + k + 1) % every == 0:
                        record(states[k], pts[k], applied[k], (steps + k + 1) * dt)
            steps += c
            state, points, contact = states[-1], pts[-1], touch[-1]
        if every and rec["time"][-1] != steps * dt:
            record(state, points, applied[-1] if steps else np.zeros(D), steps * dt)
        recording = None
        if every:
            recording = {"time": np.array(rec["time"]), "q": np.array(rec["q"]), "points": np.array(rec["points"]),
                         "links": np.array(rec["links"]), "torque": np.array(rec["torque"]),
                         "props": np.array(rec["props"]).reshape(len(rec["time"]), K, 7)}
        return BatchResult(
            point_names=self.point_names, steps=np.array([steps]), elapsed=np.array([steps * dt]),
            fell=np.array([fell]), fall_step=np.array([fall_step]), unstable=np.array([unstable]),
            unstable_reason=[reason], max_torso_tilt=np.array([max_tilt]), final_points=points[None].copy(),
            min_point_z=min_z[None], max_point_z=max_z[None], final_links=self._link_poses(state)[None],
            final_q=state[self.qpos0 + self.qadr][None].copy(), final_ground_contact=contact[None].copy(),
            wall_seconds=np.array([time.perf_counter() - wall]), peak_torque=peak[None], over_effort_steps=over[None],
            longest_flight_steps=np.array([longest_flight]), final_props=state[self.prop_qpos][None].copy(),
            prop_peak_speed=prop_peak[None], prop_first_contact_step=prop_touch_step[None],
            prop_first_contact_link=prop_touch_link[None], recordings=[recording], servo=self.physics.servo,
        )
