"""Typed, range-checked parameter schema of the truck, operator, ground and simulation.

Every model in this module is frozen and forbids unknown keys, so a typo in a YAML file
is an error rather than a silently ignored value. Ranges encode physics (masses and
stiffnesses strictly positive, damping non-negative, shares in [0, 1]) plus the few
geometric consistency checks that a wrong number would otherwise turn into a broken
model much later. Units are SI and appear in every field name.

Where each value comes from is not part of these models: it lives in the `sources`
section of each YAML file and is enforced by `hislo_env.config.loader`.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

Positive = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
Finite = Annotated[float, Field(allow_inf_nan=False)]
Share = Annotated[float, Field(gt=0.0, lt=1.0, allow_inf_nan=False)]
DampingRatio = Annotated[float, Field(gt=0.0, le=2.0, allow_inf_nan=False)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


# ----------------------------------------------------------------------------- truck
class TruckGeometry(_Strict):
    """Positions in the truck frame: origin on the ground under the rear axle centre,
    x forward, y to the left, z up (the dissertation's Figure 3.1 axes)."""

    wheelbase_m: Positive
    front_track_m: Positive
    rear_dual_outer_width_m: Positive
    rear_dual_spacing_m: Positive
    tire_free_radius_m: Positive
    tire_width_m: Positive
    rear_strut_spacing_m: Positive

    chassis_rear_x_m: Finite
    chassis_length_m: Positive
    chassis_width_m: Positive
    chassis_bottom_z_m: Positive
    chassis_height_m: Positive

    body_tail_x_m: Finite
    body_headboard_x_m: Finite
    body_floor_z_m: Positive
    body_side_top_z_m: Positive
    body_inside_width_m: Positive
    body_plate_thickness_m: Positive
    body_pivot_x_m: Finite
    body_pivot_z_m: Positive
    body_pad_x_m: Finite
    body_canopy_front_x_m: Finite
    body_canopy_z_m: Positive

    cab_mount_x_m: Finite
    cab_mount_y_m: Finite
    cab_mount_z_m: Positive
    cab_length_m: Positive
    cab_width_m: Positive
    cab_height_m: Positive
    cab_mount_spacing_x_m: Positive
    cab_mount_spacing_y_m: Positive

    seat_x_in_cab_m: Finite
    seat_y_in_cab_m: Finite
    seat_height_above_floor_m: Positive

    @model_validator(mode="after")
    def _consistent(self) -> TruckGeometry:
        if not self.body_tail_x_m < self.body_pivot_x_m < self.body_pad_x_m < self.body_headboard_x_m:
            raise ValueError(
                "body geometry must satisfy body_tail_x_m < body_pivot_x_m < body_pad_x_m < "
                f"body_headboard_x_m, got {self.body_tail_x_m} < {self.body_pivot_x_m} < "
                f"{self.body_pad_x_m} < {self.body_headboard_x_m}"
            )
        if not self.body_floor_z_m < self.body_side_top_z_m:
            raise ValueError(
                f"body_side_top_z_m ({self.body_side_top_z_m}) "
                f"must be above body_floor_z_m ({self.body_floor_z_m})"
            )
        if not self.body_pivot_z_m < self.body_floor_z_m:
            raise ValueError(
                f"body_pivot_z_m ({self.body_pivot_z_m}) "
                f"must lie below the body floor ({self.body_floor_z_m})"
            )
        if self.rear_dual_spacing_m + self.tire_width_m > self.rear_dual_outer_width_m / 2:
            raise ValueError(
                f"rear duals overlap the centre: rear_dual_spacing_m + tire_width_m = "
                f"{self.rear_dual_spacing_m + self.tire_width_m} > rear_dual_outer_width_m / 2 = "
                f"{self.rear_dual_outer_width_m / 2}"
            )
        if self.chassis_bottom_z_m >= self.tire_free_radius_m * 2:
            raise ValueError(f"chassis_bottom_z_m ({self.chassis_bottom_z_m}) is above the tires")
        return self


class TruckMasses(_Strict):
    gross_machine_mass_kg: Positive
    rated_payload_kg: Positive
    empty_front_axle_share: Share
    loaded_front_axle_share: Share
    chassis_kg: Positive
    body_kg: Positive
    cab_kg: Positive
    wheel_assembly_kg: Positive
    tire_patch_kg: Positive
    seat_kg: Positive

    @model_validator(mode="after")
    def _consistent(self) -> TruckMasses:
        if self.tire_patch_kg >= self.wheel_assembly_kg:
            raise ValueError(
                f"tire_patch_kg ({self.tire_patch_kg}) must be a small part of wheel_assembly_kg "
                f"({self.wheel_assembly_kg})"
            )
        if self.rated_payload_kg >= self.gross_machine_mass_kg:
            raise ValueError(
                f"rated_payload_kg ({self.rated_payload_kg}) must be below gross_machine_mass_kg "
                f"({self.gross_machine_mass_kg})"
            )
        # The parts must make up the empty machine. The dissertation's parts (Table 6.4)
        # add to 168.6 t, 1.7 % above the spec sheet's empty mass (165.7 t); a part off
        # by orders of magnitude (seat_kg: 1e30) would otherwise surface much later as
        # a singular matrix in the static equilibrium.
        parts = self.chassis_kg + self.body_kg + self.cab_kg + 6 * self.wheel_assembly_kg + self.seat_kg
        empty = self.gross_machine_mass_kg - self.rated_payload_kg
        if abs(parts - empty) > 0.1 * empty:
            raise ValueError(
                f"chassis_kg + body_kg + cab_kg + 6 wheel_assembly_kg + seat_kg = {parts:.6g} kg must "
                "be within 10 % of the empty machine mass gross_machine_mass_kg - rated_payload_kg = "
                f"{empty:.6g} kg (seat_kg = {self.seat_kg!r}, cab_kg = {self.cab_kg!r})"
            )
        return self


class Suspension(_Strict):
    """Hydro-pneumatic struts, linearised (the dissertation's K = M g / stroke)."""

    rear_stiffness_n_per_m: Positive
    rear_damping_ns_per_m: NonNegative
    front_stiffness_n_per_m: Positive
    front_damping_ns_per_m: NonNegative
    rear_stroke_m: Positive
    front_stroke_m: Positive


class BodyMount(_Strict):
    """Body pads between dump body and frame (K1, C1), as an equivalent vertical
    spring at the pad centroid; the body also pivots on its rear hinge pins."""

    stiffness_n_per_m: Positive
    damping_ns_per_m: NonNegative


class Tire(_Strict):
    """One 40.00R57 tire, linear in each direction at the contact patch."""

    vertical_stiffness_n_per_m: Positive
    vertical_damping_ns_per_m: NonNegative
    lateral_stiffness_n_per_m: Positive
    lateral_damping_ns_per_m: NonNegative
    longitudinal_stiffness_n_per_m: Positive
    longitudinal_damping_ns_per_m: NonNegative


class CabMount(_Strict):
    """All cab (ROPS) isolation mounts together (K4, C4 for the vertical direction)."""

    vertical_stiffness_n_per_m: Positive
    vertical_damping_ns_per_m: NonNegative
    shear_stiffness_ratio: Annotated[float, Field(gt=0.0, le=5.0)]


class Seat(_Strict):
    """Suspension seat (K5, C5) with end stops."""

    stiffness_n_per_m: Positive
    damping_ns_per_m: NonNegative
    travel_m: Annotated[float, Field(gt=0.0, le=0.2)]
    end_stop_frequency_hz: Annotated[float, Field(gt=0.5, le=200.0)]
    end_stop_damping_ratio: DampingRatio


class TruckConfig(_Strict):
    name: str
    geometry: TruckGeometry
    masses: TruckMasses
    suspension: Suspension
    body_mount: BodyMount
    tire: Tire
    cab_mount: CabMount
    seat: Seat


# -------------------------------------------------------------------------- operator
class OperatorLink(_Strict):
    """Spring-damper between two segments of the seated operator."""

    vertical_stiffness_n_per_m: Positive
    vertical_damping_ns_per_m: NonNegative
    horizontal_stiffness_n_per_m: Positive
    horizontal_damping_ns_per_m: NonNegative


class OperatorBackrest(_Strict):
    """Fore-aft (x) spring-damper between a segment and the seat's backrest, which rides on
    the seat suspension: contact of the back with the backrest, as seated-body models with a
    backrest represent it."""

    horizontal_stiffness_n_per_m: Positive
    horizontal_damping_ns_per_m: NonNegative


class OperatorSegment(_Strict):
    name: str
    mass_kg: Annotated[float, Field(gt=0.0, le=300.0, allow_inf_nan=False)]  # a part of a seated person
    cg_height_m: Positive
    link: OperatorLink
    backrest: OperatorBackrest | None = None


class OperatorConfig(_Strict):
    """A chain of lumped masses above the seat pan, lowest first. Each segment's link
    connects it to the one below (the first to the seat pan); a segment may also lean on
    the backrest. ``pan_mass_kg`` moves rigidly with the seat pan (the part of the thighs
    and pelvis that models of the seated body fix to the seat)."""

    name: str
    pan_mass_kg: Annotated[float, Field(ge=0.0, le=100.0, allow_inf_nan=False)] = 0.0
    segments: Annotated[list[OperatorSegment], Field(min_length=1, max_length=8)]
    lumbar_segment: str
    lumbar_height_m: Positive
    cervical_segment: str
    cervical_height_m: Positive

    @model_validator(mode="after")
    def _consistent(self) -> OperatorConfig:
        names = [s.name for s in self.segments]
        if len(set(names)) != len(names):
            raise ValueError(f"operator segment names must be unique, got {names}")
        for field in ("lumbar_segment", "cervical_segment"):
            if getattr(self, field) not in names:
                raise ValueError(f"{field} = {getattr(self, field)!r} is not one of the segments {names}")
        heights = [s.cg_height_m for s in self.segments]
        if heights != sorted(heights):
            raise ValueError(f"operator segments must be listed from the seat upwards, got heights {heights}")
        return self

    @property
    def mass_kg(self) -> float:
        """Everything the seat pan carries, kg."""
        return float(self.pan_mass_kg + sum(s.mass_kg for s in self.segments))


# ---------------------------------------------------------------------------- ground
class HalfSpaceGround(_Strict):
    """Elastic half-space under each tire contact patch (rigid circular footing:
    Lysmer's vertical and Hall's horizontal analogs, `hislo_env.model.ground`)."""

    name: str
    youngs_modulus_pa: Positive
    poisson_ratio: Annotated[float, Field(ge=0.0, lt=0.5)]
    density_kg_per_m3: Positive
    contact_radius_m: Positive


# --------------------------------------------------------------- 9-DOF (as printed)
class NineDofConfig(_Strict):
    """Lumped parameters of the dissertation's 9-DOF model (eq. 3.35), given directly.

    Used for the dissertation's own parameter set, where masses, springs and the
    geometry implied by its matrix A.3 are taken as printed. The project's 9-DOF model
    is instead derived from the 3D truck configuration (`hislo_env.reference.ninedof`).
    """

    name: str
    m0_rear_kg: Positive
    m0_front_kg: Positive
    m1_body_kg: Positive
    m2_chassis_kg: Positive
    m3_rear_unsprung_kg: Positive
    m4_front_unsprung_kg: Positive
    m5_cab_kg: Positive
    m6_seat_kg: Positive
    i2_chassis_pitch_kg_m2: Positive
    k0_ground_n_per_m: Positive
    c0_ground_ns_per_m: NonNegative
    k1_body_n_per_m: Positive
    c1_body_ns_per_m: NonNegative
    k2r_rear_suspension_n_per_m: Positive
    c2r_rear_suspension_ns_per_m: NonNegative
    k2f_front_suspension_n_per_m: Positive
    c2f_front_suspension_ns_per_m: NonNegative
    k3r_rear_tires_n_per_m: Positive
    c3r_rear_tires_ns_per_m: NonNegative
    k3f_front_tires_n_per_m: Positive
    c3f_front_tires_ns_per_m: NonNegative
    k4_cab_n_per_m: Positive
    c4_cab_ns_per_m: NonNegative
    k5_seat_n_per_m: Positive
    c5_seat_ns_per_m: NonNegative
    a_body_offset_m: Finite
    d_rear_axle_offset_m: Positive
    e_front_axle_offset_m: Positive
    f_cab_offset_m: Finite


# -------------------------------------------------------------------------- material
class ContactModel(_Strict):
    """MuJoCo soft-contact parameters of one kind of contact (solref = time constant
    and damping ratio; friction = sliding, torsional, rolling)."""

    timeconst_s: Annotated[float, Field(gt=0.0, le=0.2)]
    damping_ratio: DampingRatio
    sliding_friction: Annotated[float, Field(gt=0.0, le=2.0)]
    torsional_friction_m: NonNegative
    rolling_friction_m: NonNegative


class MaterialConfig(_Strict):
    """Dug material as discrete lumps (spheres) with a log-normal size distribution."""

    name: str
    particle_density_kg_per_m3: Annotated[float, Field(gt=500.0, lt=5000.0)]
    bulk_density_kg_per_m3: Annotated[float, Field(gt=300.0, lt=5000.0)]
    median_diameter_m: Positive
    geometric_std: Annotated[float, Field(ge=1.0, le=5.0)]
    min_diameter_m: Positive
    max_diameter_m: Positive
    angle_of_repose_deg: Annotated[float, Field(gt=10.0, lt=60.0)]
    on_steel: ContactModel
    on_material: ContactModel
    on_pile: ContactModel

    @model_validator(mode="after")
    def _consistent(self) -> MaterialConfig:
        if not self.min_diameter_m <= self.median_diameter_m <= self.max_diameter_m:
            raise ValueError(
                f"need min_diameter_m <= median_diameter_m <= max_diameter_m, got {self.min_diameter_m}, "
                f"{self.median_diameter_m}, {self.max_diameter_m}"
            )
        if self.bulk_density_kg_per_m3 > self.particle_density_kg_per_m3:
            raise ValueError(
                f"bulk_density_kg_per_m3 ({self.bulk_density_kg_per_m3}) "
                f"cannot exceed particle_density_kg_per_m3 ({self.particle_density_kg_per_m3})"
            )
        return self


# ---------------------------------------------------------------------------- shovel
class ShovelConfig(_Strict):
    """Rope shovel dipper over the truck: capacity, bottom door, hoist, loading cycle."""

    name: str
    pass_mass_kg: Positive
    max_release_rate_kg_per_s: Positive
    door_opening_time_s: Annotated[float, Field(ge=0.0, le=10.0)]
    door_length_m: Positive
    door_width_m: Positive
    hoist_speed_mps: Positive
    max_door_height_above_ground_m: Positive
    min_height_above_floor_m: Positive
    pile_clearance_m: NonNegative
    swing_dig_swing_s: Positive
    spot_noise_m: NonNegative


# ------------------------------------------------------------------- environment
class RewardConfig(_Strict):
    """Reward = exposure term + time term + spill term (all <= 0)."""

    measure: Literal["vdv", "aw_energy", "iso2631_5"]
    exposure_scale: Positive
    time_cost_per_s: NonNegative
    spill_cost_per_t: NonNegative


class EnvConfig(_Strict):
    """The GentleDump environment: which parts, the loading cycle, the control loop."""

    truck: str
    ground: str
    operator: str
    material: str
    shovel: str
    simulation: str
    n_passes: Annotated[int, Field(ge=1, le=10)]
    control_period_s: Annotated[float, Field(gt=0.0, le=1.0)]
    absorb_settled: bool
    n_lumps: Annotated[int, Field(ge=1, le=2000)]
    settle_speed_mps: Positive
    settled_seat_rms_mps2: Positive
    settle_time_limit_s: Positive
    pass_time_limit_s: Positive
    max_episode_steps: Annotated[int, Field(ge=1)]
    reward: RewardConfig


# ------------------------------------------------------------------------- fast tier
class FastTierConfig(_Strict):
    """The reduced-order tier (hislo/GentleDumpFast-v2): the linear truck's payload grid
    and the few parameters of its load model, fitted to full-env episodes
    (``hislo-fit-fast``), with the fit's provenance."""

    payload_step_kg: Annotated[float, Field(ge=100.0, le=50000.0)]
    steel_timeconst_s: Annotated[float, Field(gt=0.0005, le=0.2)]
    material_timeconst_s: Annotated[float, Field(gt=0.0005, le=0.5)]
    restitution: Annotated[float, Field(ge=0.0, le=1.0)]
    pile_repose_deg: Annotated[float, Field(gt=5.0, lt=60.0)]
    material_contact_height_m: NonNegative
    # Which spill model (`hislo_env.simulation.fast`): "impact_speed", the probability
    # spill_fraction + spill_per_mps x impact speed (GentleDumpFast-v2's, configs/fast/default),
    # or "logistic", the per-lump fit to the full env's traces (configs/fast/logistic_spill);
    # the other model's fields are kept at 0.
    spill_model: Literal["impact_speed", "logistic"]
    spill_fraction: Annotated[float, Field(ge=0.0, le=1.0)]
    spill_per_mps: Annotated[float, Field(ge=0.0, le=1.0)]
    # The spill model's logistic coefficients (`hislo_env.simulation.spill`), fitted per lump
    # to the full env's traces (hislo-fit-fast --spill).
    spill_logit_intercept: Annotated[float, Field(ge=-50.0, le=50.0)]
    spill_logit_per_body_t: Annotated[float, Field(ge=-1.0, le=1.0)]
    spill_logit_per_forward_m: Annotated[float, Field(ge=-20.0, le=20.0)]
    spill_logit_per_radius_m: Annotated[float, Field(ge=-50.0, le=50.0)]
    door_throughput_kg_per_s: Annotated[float, Field(gt=1000.0, le=1e6)]
    # How fast the door lets lumps out (`hislo_env.simulation.fast`): "throughput" (GentleDumpFast-v2's),
    # no faster than door_throughput_kg_per_s, fitted; "placement", the full env's own rule: a lump
    # takes a random free place in the opening, clear of the lumps in flight, or waits (the door's
    # throughput then follows from the stream's speed; door_throughput_kg_per_s is not used).
    door_model: Literal["throughput", "placement"] = "throughput"
    # How a landing lump loads the body (`hislo_env.simulation.fast`): "vertical" (GentleDumpFast-v2's),
    # a vertical impulse (1 + restitution) m v on the truck's three inputs (Fz, Mx, My); "slope", on the
    # heap a lump lands on a slope of pile_repose_deg: the impulse has the slope's horizontal part, the
    # lump then rolls down the heap (accelerating at roll_accel_mps2 along it, negative: slowing) and
    # gives its momentum back where it stops, all six components of the load driving the truck
    # (bench/wrench_replay.py: the seat's x and y need the horizontal ones).
    landing_model: Literal["vertical", "slope"] = "vertical"
    roll_accel_mps2: Annotated[float, Field(ge=-20.0, le=20.0, allow_inf_nan=False)] = 0.0
    # The fraction of its velocity along the slope a lump keeps when it lands there: 5/7 rolls
    # without slipping; friction and rolling resistance (the full env's lumps have 0.3 m) hold it
    # back to less.
    slope_speed_fraction: Annotated[float, Field(ge=0.0, le=1.0, allow_inf_nan=False)] = 5.0 / 7.0
    provenance: dict[str, str] = {}


# ------------------------------------------------------------------------ simulation
class SimulationConfig(_Strict):
    timestep_s: Annotated[float, Field(gt=1e-6, le=0.01)]
    integrator: Literal["implicitfast", "implicit", "Euler", "RK4"]


# ------------------------------------------------------------------------ conditions
Scale = Annotated[float, Field(ge=0.25, le=4.0, allow_inf_nan=False)]
# MaterialConfig's bounds.
ParticleDensity = Annotated[float, Field(gt=500.0, lt=5000.0, allow_inf_nan=False)]
BulkDensity = Annotated[float, Field(gt=300.0, lt=5000.0, allow_inf_nan=False)]


class Conditions(_Strict):
    """One episode's operating conditions (SI units; None keeps the env's configured
    value): the material's densities and lump-size distribution, the payload already in
    the truck, the ground config, and the truck's suspension, tires and seat (factors on
    the configured values where one factor moves parameters derived together, absolute
    where the documented uncertainty is absolute). `hislo_env.config.conditions` applies
    them."""

    particle_density_kg_per_m3: ParticleDensity | None = None
    bulk_density_kg_per_m3: BulkDensity | None = None
    median_diameter_m: Positive | None = None
    geometric_std: Annotated[float, Field(ge=1.0, le=5.0, allow_inf_nan=False)] | None = None
    initial_payload_kg: NonNegative | None = None
    ground: str | None = None
    suspension_stiffness_scale: Scale | None = None
    suspension_damping_scale: Scale | None = None
    tire_stiffness_scale: Scale | None = None
    seat_stiffness_n_per_m: Positive | None = None
    seat_damping_ns_per_m: NonNegative | None = None


class Range(_Strict):
    """A condition drawn uniformly from [low, high]."""

    low: Finite
    high: Finite

    @model_validator(mode="after")
    def _ordered(self) -> Range:
        if self.low > self.high:
            raise ValueError(f"low = {self.low!r} must not exceed high = {self.high!r}")
        return self


class Choices(_Strict):
    """A condition drawn uniformly from a set of config names."""

    choices: Annotated[list[str], Field(min_length=1)]


class RandomizationSpec(_Strict):
    """What domain randomisation draws: a range or choices per condition (a condition
    left out keeps its configured value). Both ends of every range must be valid
    `Conditions` values."""

    particle_density_kg_per_m3: Range | None = None
    bulk_density_kg_per_m3: Range | None = None
    median_diameter_m: Range | None = None
    geometric_std: Range | None = None
    initial_payload_kg: Range | None = None
    ground: Choices | None = None
    suspension_stiffness_scale: Range | None = None
    suspension_damping_scale: Range | None = None
    tire_stiffness_scale: Range | None = None
    seat_stiffness_n_per_m: Range | None = None
    seat_damping_ns_per_m: Range | None = None

    @model_validator(mode="after")
    def _within_bounds(self) -> RandomizationSpec:
        from pydantic import ValidationError

        for name in type(self).model_fields:
            spec = getattr(self, name)
            if isinstance(spec, Range):
                for end in (spec.low, spec.high):
                    try:
                        Conditions(**{name: end})
                    except ValidationError as err:
                        raise ValueError(f"{name} = {end!r}: {err.errors()[0]['msg']}") from None
        return self


class ConditionSets(_Strict):
    """Named condition sets, e.g. held-out corner cases for evaluation."""

    sets: Annotated[dict[str, Conditions], Field(min_length=1)]
