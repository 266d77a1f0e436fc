from google.protobuf.internal import containers as _containers
from google.protobuf.internal import enum_type_wrapper as _enum_type_wrapper
from google.protobuf import descriptor as _descriptor
from google.protobuf import message as _message
from collections.abc import Iterable as _Iterable, Mapping as _Mapping
from typing import ClassVar as _ClassVar, Optional as _Optional, Union as _Union

DESCRIPTOR: _descriptor.FileDescriptor

class LinkModel(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    LINK_MODEL_UNSPECIFIED: _ClassVar[LinkModel]
    LINK_MODEL_SLENDER: _ClassVar[LinkModel]
    LINK_MODEL_EXACT: _ClassVar[LinkModel]

class Move(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    MOVE_UNSPECIFIED: _ClassVar[Move]
    MOVE_LINEAR: _ClassVar[Move]
    MOVE_ARC: _ClassVar[Move]
    MOVE_RAPID: _ClassVar[Move]

class OnViolation(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    ON_VIOLATION_UNSPECIFIED: _ClassVar[OnViolation]
    ON_VIOLATION_REPORT: _ClassVar[OnViolation]
    ON_VIOLATION_REJECT: _ClassVar[OnViolation]
    ON_VIOLATION_SLOW_DOWN: _ClassVar[OnViolation]

class Timing(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    TIMING_UNSPECIFIED: _ClassVar[Timing]
    TIMING_MACHINE: _ClassVar[Timing]
    TIMING_COORDINATE: _ClassVar[Timing]

class GcodeUnits(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    GCODE_UNITS_UNSPECIFIED: _ClassVar[GcodeUnits]
    GCODE_UNITS_MM: _ClassVar[GcodeUnits]
    GCODE_UNITS_INCH: _ClassVar[GcodeUnits]

class GcodeAngles(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    GCODE_ANGLES_UNSPECIFIED: _ClassVar[GcodeAngles]
    GCODE_ANGLES_DIRECT: _ClassVar[GcodeAngles]
    GCODE_ANGLES_LINUXCNC_RPY: _ClassVar[GcodeAngles]
    GCODE_ANGLES_PI_UVW: _ClassVar[GcodeAngles]

class GcodeRapid(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    GCODE_RAPID_UNSPECIFIED: _ClassVar[GcodeRapid]
    GCODE_RAPID_LINEAR: _ClassVar[GcodeRapid]
    GCODE_RAPID_SLIDER: _ClassVar[GcodeRapid]

class GridKind(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    GRID_KIND_UNSPECIFIED: _ClassVar[GridKind]
    GRID_KIND_SLICE: _ClassVar[GridKind]
    GRID_KIND_BOX: _ClassVar[GridKind]
    GRID_KIND_TILT: _ClassVar[GridKind]

class HeatValue(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    HEAT_VALUE_UNSPECIFIED: _ClassVar[HeatValue]
    HEAT_VALUE_STROKE_MARGIN: _ClassVar[HeatValue]
    HEAT_VALUE_JOINT_ANGLE: _ClassVar[HeatValue]
    HEAT_VALUE_T1_CONDITION: _ClassVar[HeatValue]
    HEAT_VALUE_FORCE_RATIO: _ClassVar[HeatValue]

class CalibrationGroup(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    CALIBRATION_GROUP_UNSPECIFIED: _ClassVar[CalibrationGroup]
    CALIBRATION_GROUP_RAILS: _ClassVar[CalibrationGroup]
    CALIBRATION_GROUP_ZEROS: _ClassVar[CalibrationGroup]
    CALIBRATION_GROUP_PLATFORM_JOINTS: _ClassVar[CalibrationGroup]
    CALIBRATION_GROUP_LINK_LENGTHS: _ClassVar[CalibrationGroup]

class CalibrationKind(int, metaclass=_enum_type_wrapper.EnumTypeWrapper):
    __slots__ = ()
    CALIBRATION_KIND_UNSPECIFIED: _ClassVar[CalibrationKind]
    CALIBRATION_KIND_POSE: _ClassVar[CalibrationKind]
    CALIBRATION_KIND_POINTS: _ClassVar[CalibrationKind]
    CALIBRATION_KIND_BALL_BAR: _ClassVar[CalibrationKind]
LINK_MODEL_UNSPECIFIED: LinkModel
LINK_MODEL_SLENDER: LinkModel
LINK_MODEL_EXACT: LinkModel
MOVE_UNSPECIFIED: Move
MOVE_LINEAR: Move
MOVE_ARC: Move
MOVE_RAPID: Move
ON_VIOLATION_UNSPECIFIED: OnViolation
ON_VIOLATION_REPORT: OnViolation
ON_VIOLATION_REJECT: OnViolation
ON_VIOLATION_SLOW_DOWN: OnViolation
TIMING_UNSPECIFIED: Timing
TIMING_MACHINE: Timing
TIMING_COORDINATE: Timing
GCODE_UNITS_UNSPECIFIED: GcodeUnits
GCODE_UNITS_MM: GcodeUnits
GCODE_UNITS_INCH: GcodeUnits
GCODE_ANGLES_UNSPECIFIED: GcodeAngles
GCODE_ANGLES_DIRECT: GcodeAngles
GCODE_ANGLES_LINUXCNC_RPY: GcodeAngles
GCODE_ANGLES_PI_UVW: GcodeAngles
GCODE_RAPID_UNSPECIFIED: GcodeRapid
GCODE_RAPID_LINEAR: GcodeRapid
GCODE_RAPID_SLIDER: GcodeRapid
GRID_KIND_UNSPECIFIED: GridKind
GRID_KIND_SLICE: GridKind
GRID_KIND_BOX: GridKind
GRID_KIND_TILT: GridKind
HEAT_VALUE_UNSPECIFIED: HeatValue
HEAT_VALUE_STROKE_MARGIN: HeatValue
HEAT_VALUE_JOINT_ANGLE: HeatValue
HEAT_VALUE_T1_CONDITION: HeatValue
HEAT_VALUE_FORCE_RATIO: HeatValue
CALIBRATION_GROUP_UNSPECIFIED: CalibrationGroup
CALIBRATION_GROUP_RAILS: CalibrationGroup
CALIBRATION_GROUP_ZEROS: CalibrationGroup
CALIBRATION_GROUP_PLATFORM_JOINTS: CalibrationGroup
CALIBRATION_GROUP_LINK_LENGTHS: CalibrationGroup
CALIBRATION_KIND_UNSPECIFIED: CalibrationKind
CALIBRATION_KIND_POSE: CalibrationKind
CALIBRATION_KIND_POINTS: CalibrationKind
CALIBRATION_KIND_BALL_BAR: CalibrationKind

class RobotRef(_message.Message):
    __slots__ = ("name", "inline")
    NAME_FIELD_NUMBER: _ClassVar[int]
    INLINE_FIELD_NUMBER: _ClassVar[int]
    name: str
    inline: Robot
    def __init__(self, name: _Optional[str] = ..., inline: _Optional[_Union[Robot, _Mapping]] = ...) -> None: ...

class Wrench(_message.Message):
    __slots__ = ("force", "moment")
    FORCE_FIELD_NUMBER: _ClassVar[int]
    MOMENT_FIELD_NUMBER: _ClassVar[int]
    force: _containers.RepeatedScalarFieldContainer[float]
    moment: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, force: _Optional[_Iterable[float]] = ..., moment: _Optional[_Iterable[float]] = ...) -> None: ...

class Body(_message.Message):
    __slots__ = ("mass", "cg", "inertia")
    MASS_FIELD_NUMBER: _ClassVar[int]
    CG_FIELD_NUMBER: _ClassVar[int]
    INERTIA_FIELD_NUMBER: _ClassVar[int]
    mass: float
    cg: _containers.RepeatedScalarFieldContainer[float]
    inertia: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, mass: _Optional[float] = ..., cg: _Optional[_Iterable[float]] = ..., inertia: _Optional[_Iterable[float]] = ...) -> None: ...

class Singularity(_message.Message):
    __slots__ = ("t1_condition", "min_transmission", "min_transmission_leg")
    T1_CONDITION_FIELD_NUMBER: _ClassVar[int]
    MIN_TRANSMISSION_FIELD_NUMBER: _ClassVar[int]
    MIN_TRANSMISSION_LEG_FIELD_NUMBER: _ClassVar[int]
    t1_condition: float
    min_transmission: float
    min_transmission_leg: int
    def __init__(self, t1_condition: _Optional[float] = ..., min_transmission: _Optional[float] = ..., min_transmission_leg: _Optional[int] = ...) -> None: ...

class Violation(_message.Message):
    __slots__ = ("kind", "leg", "value", "limit")
    KIND_FIELD_NUMBER: _ClassVar[int]
    LEG_FIELD_NUMBER: _ClassVar[int]
    VALUE_FIELD_NUMBER: _ClassVar[int]
    LIMIT_FIELD_NUMBER: _ClassVar[int]
    kind: str
    leg: int
    value: float
    limit: float
    def __init__(self, kind: _Optional[str] = ..., leg: _Optional[int] = ..., value: _Optional[float] = ..., limit: _Optional[float] = ...) -> None: ...

class Robot(_message.Message):
    __slots__ = ("name", "legs", "link", "slider", "platform", "gravity", "home", "friction", "limits", "tool", "drive")
    NAME_FIELD_NUMBER: _ClassVar[int]
    LEGS_FIELD_NUMBER: _ClassVar[int]
    LINK_FIELD_NUMBER: _ClassVar[int]
    SLIDER_FIELD_NUMBER: _ClassVar[int]
    PLATFORM_FIELD_NUMBER: _ClassVar[int]
    GRAVITY_FIELD_NUMBER: _ClassVar[int]
    HOME_FIELD_NUMBER: _ClassVar[int]
    FRICTION_FIELD_NUMBER: _ClassVar[int]
    LIMITS_FIELD_NUMBER: _ClassVar[int]
    TOOL_FIELD_NUMBER: _ClassVar[int]
    DRIVE_FIELD_NUMBER: _ClassVar[int]
    name: str
    legs: _containers.RepeatedCompositeFieldContainer[Leg]
    link: Link
    slider: Slider
    platform: Body
    gravity: _containers.RepeatedScalarFieldContainer[float]
    home: _containers.RepeatedScalarFieldContainer[float]
    friction: Friction
    limits: Limits
    tool: Body
    drive: Drive
    def __init__(self, name: _Optional[str] = ..., legs: _Optional[_Iterable[_Union[Leg, _Mapping]]] = ..., link: _Optional[_Union[Link, _Mapping]] = ..., slider: _Optional[_Union[Slider, _Mapping]] = ..., platform: _Optional[_Union[Body, _Mapping]] = ..., gravity: _Optional[_Iterable[float]] = ..., home: _Optional[_Iterable[float]] = ..., friction: _Optional[_Union[Friction, _Mapping]] = ..., limits: _Optional[_Union[Limits, _Mapping]] = ..., tool: _Optional[_Union[Body, _Mapping]] = ..., drive: _Optional[_Union[Drive, _Mapping]] = ...) -> None: ...

class Drive(_message.Message):
    __slots__ = ("screw_lead", "efficiency", "motor_inertia", "screw_inertia", "gear_ratio", "encoder_counts")
    SCREW_LEAD_FIELD_NUMBER: _ClassVar[int]
    EFFICIENCY_FIELD_NUMBER: _ClassVar[int]
    MOTOR_INERTIA_FIELD_NUMBER: _ClassVar[int]
    SCREW_INERTIA_FIELD_NUMBER: _ClassVar[int]
    GEAR_RATIO_FIELD_NUMBER: _ClassVar[int]
    ENCODER_COUNTS_FIELD_NUMBER: _ClassVar[int]
    screw_lead: float
    efficiency: float
    motor_inertia: float
    screw_inertia: float
    gear_ratio: float
    encoder_counts: float
    def __init__(self, screw_lead: _Optional[float] = ..., efficiency: _Optional[float] = ..., motor_inertia: _Optional[float] = ..., screw_inertia: _Optional[float] = ..., gear_ratio: _Optional[float] = ..., encoder_counts: _Optional[float] = ...) -> None: ...

class Leg(_message.Message):
    __slots__ = ("rail_start", "rail_end", "platform_joint", "u_axis", "zero", "link_length", "drive")
    RAIL_START_FIELD_NUMBER: _ClassVar[int]
    RAIL_END_FIELD_NUMBER: _ClassVar[int]
    PLATFORM_JOINT_FIELD_NUMBER: _ClassVar[int]
    U_AXIS_FIELD_NUMBER: _ClassVar[int]
    ZERO_FIELD_NUMBER: _ClassVar[int]
    LINK_LENGTH_FIELD_NUMBER: _ClassVar[int]
    DRIVE_FIELD_NUMBER: _ClassVar[int]
    rail_start: _containers.RepeatedScalarFieldContainer[float]
    rail_end: _containers.RepeatedScalarFieldContainer[float]
    platform_joint: _containers.RepeatedScalarFieldContainer[float]
    u_axis: _containers.RepeatedScalarFieldContainer[float]
    zero: float
    link_length: float
    drive: Drive
    def __init__(self, rail_start: _Optional[_Iterable[float]] = ..., rail_end: _Optional[_Iterable[float]] = ..., platform_joint: _Optional[_Iterable[float]] = ..., u_axis: _Optional[_Iterable[float]] = ..., zero: _Optional[float] = ..., link_length: _Optional[float] = ..., drive: _Optional[_Union[Drive, _Mapping]] = ...) -> None: ...

class Link(_message.Message):
    __slots__ = ("length", "mass", "inertia")
    LENGTH_FIELD_NUMBER: _ClassVar[int]
    MASS_FIELD_NUMBER: _ClassVar[int]
    INERTIA_FIELD_NUMBER: _ClassVar[int]
    length: float
    mass: float
    inertia: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, length: _Optional[float] = ..., mass: _Optional[float] = ..., inertia: _Optional[_Iterable[float]] = ...) -> None: ...

class Slider(_message.Message):
    __slots__ = ("mass",)
    MASS_FIELD_NUMBER: _ClassVar[int]
    mass: float
    def __init__(self, mass: _Optional[float] = ...) -> None: ...

class Friction(_message.Message):
    __slots__ = ("slider_viscous", "slider_coulomb", "screw_torque", "screw_lead", "u_viscous", "u_coulomb", "s_viscous", "s_coulomb")
    SLIDER_VISCOUS_FIELD_NUMBER: _ClassVar[int]
    SLIDER_COULOMB_FIELD_NUMBER: _ClassVar[int]
    SCREW_TORQUE_FIELD_NUMBER: _ClassVar[int]
    SCREW_LEAD_FIELD_NUMBER: _ClassVar[int]
    U_VISCOUS_FIELD_NUMBER: _ClassVar[int]
    U_COULOMB_FIELD_NUMBER: _ClassVar[int]
    S_VISCOUS_FIELD_NUMBER: _ClassVar[int]
    S_COULOMB_FIELD_NUMBER: _ClassVar[int]
    slider_viscous: float
    slider_coulomb: float
    screw_torque: float
    screw_lead: float
    u_viscous: float
    u_coulomb: float
    s_viscous: float
    s_coulomb: float
    def __init__(self, slider_viscous: _Optional[float] = ..., slider_coulomb: _Optional[float] = ..., screw_torque: _Optional[float] = ..., screw_lead: _Optional[float] = ..., u_viscous: _Optional[float] = ..., u_coulomb: _Optional[float] = ..., s_viscous: _Optional[float] = ..., s_coulomb: _Optional[float] = ...) -> None: ...

class Limits(_message.Message):
    __slots__ = ("stroke_margin", "slider_speed", "slider_acceleration", "slider_jerk", "force", "u_angle", "s_angle", "max_condition")
    STROKE_MARGIN_FIELD_NUMBER: _ClassVar[int]
    SLIDER_SPEED_FIELD_NUMBER: _ClassVar[int]
    SLIDER_ACCELERATION_FIELD_NUMBER: _ClassVar[int]
    SLIDER_JERK_FIELD_NUMBER: _ClassVar[int]
    FORCE_FIELD_NUMBER: _ClassVar[int]
    U_ANGLE_FIELD_NUMBER: _ClassVar[int]
    S_ANGLE_FIELD_NUMBER: _ClassVar[int]
    MAX_CONDITION_FIELD_NUMBER: _ClassVar[int]
    stroke_margin: float
    slider_speed: float
    slider_acceleration: float
    slider_jerk: float
    force: float
    u_angle: float
    s_angle: float
    max_condition: float
    def __init__(self, stroke_margin: _Optional[float] = ..., slider_speed: _Optional[float] = ..., slider_acceleration: _Optional[float] = ..., slider_jerk: _Optional[float] = ..., force: _Optional[float] = ..., u_angle: _Optional[float] = ..., s_angle: _Optional[float] = ..., max_condition: _Optional[float] = ...) -> None: ...

class ListRobotsRequest(_message.Message):
    __slots__ = ()
    def __init__(self) -> None: ...

class ListRobotsResponse(_message.Message):
    __slots__ = ("names",)
    NAMES_FIELD_NUMBER: _ClassVar[int]
    names: _containers.RepeatedScalarFieldContainer[str]
    def __init__(self, names: _Optional[_Iterable[str]] = ...) -> None: ...

class GetRobotRequest(_message.Message):
    __slots__ = ("name",)
    NAME_FIELD_NUMBER: _ClassVar[int]
    name: str
    def __init__(self, name: _Optional[str] = ...) -> None: ...

class EvaluateRequest(_message.Message):
    __slots__ = ("robot", "link_model", "friction", "link_inertia", "wrench", "payload", "contributions", "friction_tolerance", "samples", "include", "sample_columns")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    LINK_MODEL_FIELD_NUMBER: _ClassVar[int]
    FRICTION_FIELD_NUMBER: _ClassVar[int]
    LINK_INERTIA_FIELD_NUMBER: _ClassVar[int]
    WRENCH_FIELD_NUMBER: _ClassVar[int]
    PAYLOAD_FIELD_NUMBER: _ClassVar[int]
    CONTRIBUTIONS_FIELD_NUMBER: _ClassVar[int]
    FRICTION_TOLERANCE_FIELD_NUMBER: _ClassVar[int]
    SAMPLES_FIELD_NUMBER: _ClassVar[int]
    INCLUDE_FIELD_NUMBER: _ClassVar[int]
    SAMPLE_COLUMNS_FIELD_NUMBER: _ClassVar[int]
    robot: RobotRef
    link_model: LinkModel
    friction: bool
    link_inertia: bool
    wrench: Wrench
    payload: Body
    contributions: bool
    friction_tolerance: float
    samples: _containers.RepeatedCompositeFieldContainer[SampleIn]
    include: Groups
    sample_columns: SampleInColumns
    def __init__(self, robot: _Optional[_Union[RobotRef, _Mapping]] = ..., link_model: _Optional[_Union[LinkModel, str]] = ..., friction: _Optional[bool] = ..., link_inertia: _Optional[bool] = ..., wrench: _Optional[_Union[Wrench, _Mapping]] = ..., payload: _Optional[_Union[Body, _Mapping]] = ..., contributions: _Optional[bool] = ..., friction_tolerance: _Optional[float] = ..., samples: _Optional[_Iterable[_Union[SampleIn, _Mapping]]] = ..., include: _Optional[_Union[Groups, _Mapping]] = ..., sample_columns: _Optional[_Union[SampleInColumns, _Mapping]] = ...) -> None: ...

class SampleInColumns(_message.Message):
    __slots__ = ("t", "pose", "velocity", "acceleration")
    T_FIELD_NUMBER: _ClassVar[int]
    POSE_FIELD_NUMBER: _ClassVar[int]
    VELOCITY_FIELD_NUMBER: _ClassVar[int]
    ACCELERATION_FIELD_NUMBER: _ClassVar[int]
    t: _containers.RepeatedScalarFieldContainer[float]
    pose: _containers.RepeatedScalarFieldContainer[float]
    velocity: _containers.RepeatedScalarFieldContainer[float]
    acceleration: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, t: _Optional[_Iterable[float]] = ..., pose: _Optional[_Iterable[float]] = ..., velocity: _Optional[_Iterable[float]] = ..., acceleration: _Optional[_Iterable[float]] = ...) -> None: ...

class EvaluateColumns(_message.Message):
    __slots__ = ("t", "slider_position", "slider_velocity", "slider_acceleration", "force", "f_a", "f_b", "normal", "u_moment", "friction_slider", "friction_u_joint", "friction_s_joint", "friction_iterations", "friction_change", "friction_method", "slider_inertia", "link_inertia", "platform", "gravity", "wrench", "slider_friction", "u_friction", "s_friction", "link_direction", "link_angular_velocity", "link_angular_acceleration", "u_angle", "s_angle", "stroke_margin", "t1_condition", "min_transmission", "min_transmission_leg", "violations", "violation_sample", "motor_torque", "motor_speed", "motor_position")
    T_FIELD_NUMBER: _ClassVar[int]
    SLIDER_POSITION_FIELD_NUMBER: _ClassVar[int]
    SLIDER_VELOCITY_FIELD_NUMBER: _ClassVar[int]
    SLIDER_ACCELERATION_FIELD_NUMBER: _ClassVar[int]
    FORCE_FIELD_NUMBER: _ClassVar[int]
    F_A_FIELD_NUMBER: _ClassVar[int]
    F_B_FIELD_NUMBER: _ClassVar[int]
    NORMAL_FIELD_NUMBER: _ClassVar[int]
    U_MOMENT_FIELD_NUMBER: _ClassVar[int]
    FRICTION_SLIDER_FIELD_NUMBER: _ClassVar[int]
    FRICTION_U_JOINT_FIELD_NUMBER: _ClassVar[int]
    FRICTION_S_JOINT_FIELD_NUMBER: _ClassVar[int]
    FRICTION_ITERATIONS_FIELD_NUMBER: _ClassVar[int]
    FRICTION_CHANGE_FIELD_NUMBER: _ClassVar[int]
    FRICTION_METHOD_FIELD_NUMBER: _ClassVar[int]
    SLIDER_INERTIA_FIELD_NUMBER: _ClassVar[int]
    LINK_INERTIA_FIELD_NUMBER: _ClassVar[int]
    PLATFORM_FIELD_NUMBER: _ClassVar[int]
    GRAVITY_FIELD_NUMBER: _ClassVar[int]
    WRENCH_FIELD_NUMBER: _ClassVar[int]
    SLIDER_FRICTION_FIELD_NUMBER: _ClassVar[int]
    U_FRICTION_FIELD_NUMBER: _ClassVar[int]
    S_FRICTION_FIELD_NUMBER: _ClassVar[int]
    LINK_DIRECTION_FIELD_NUMBER: _ClassVar[int]
    LINK_ANGULAR_VELOCITY_FIELD_NUMBER: _ClassVar[int]
    LINK_ANGULAR_ACCELERATION_FIELD_NUMBER: _ClassVar[int]
    U_ANGLE_FIELD_NUMBER: _ClassVar[int]
    S_ANGLE_FIELD_NUMBER: _ClassVar[int]
    STROKE_MARGIN_FIELD_NUMBER: _ClassVar[int]
    T1_CONDITION_FIELD_NUMBER: _ClassVar[int]
    MIN_TRANSMISSION_FIELD_NUMBER: _ClassVar[int]
    MIN_TRANSMISSION_LEG_FIELD_NUMBER: _ClassVar[int]
    VIOLATIONS_FIELD_NUMBER: _ClassVar[int]
    VIOLATION_SAMPLE_FIELD_NUMBER: _ClassVar[int]
    MOTOR_TORQUE_FIELD_NUMBER: _ClassVar[int]
    MOTOR_SPEED_FIELD_NUMBER: _ClassVar[int]
    MOTOR_POSITION_FIELD_NUMBER: _ClassVar[int]
    t: _containers.RepeatedScalarFieldContainer[float]
    slider_position: _containers.RepeatedScalarFieldContainer[float]
    slider_velocity: _containers.RepeatedScalarFieldContainer[float]
    slider_acceleration: _containers.RepeatedScalarFieldContainer[float]
    force: _containers.RepeatedScalarFieldContainer[float]
    f_a: _containers.RepeatedScalarFieldContainer[float]
    f_b: _containers.RepeatedScalarFieldContainer[float]
    normal: _containers.RepeatedScalarFieldContainer[float]
    u_moment: _containers.RepeatedScalarFieldContainer[float]
    friction_slider: _containers.RepeatedScalarFieldContainer[float]
    friction_u_joint: _containers.RepeatedScalarFieldContainer[float]
    friction_s_joint: _containers.RepeatedScalarFieldContainer[float]
    friction_iterations: _containers.RepeatedScalarFieldContainer[int]
    friction_change: _containers.RepeatedScalarFieldContainer[float]
    friction_method: _containers.RepeatedScalarFieldContainer[str]
    slider_inertia: _containers.RepeatedScalarFieldContainer[float]
    link_inertia: _containers.RepeatedScalarFieldContainer[float]
    platform: _containers.RepeatedScalarFieldContainer[float]
    gravity: _containers.RepeatedScalarFieldContainer[float]
    wrench: _containers.RepeatedScalarFieldContainer[float]
    slider_friction: _containers.RepeatedScalarFieldContainer[float]
    u_friction: _containers.RepeatedScalarFieldContainer[float]
    s_friction: _containers.RepeatedScalarFieldContainer[float]
    link_direction: _containers.RepeatedScalarFieldContainer[float]
    link_angular_velocity: _containers.RepeatedScalarFieldContainer[float]
    link_angular_acceleration: _containers.RepeatedScalarFieldContainer[float]
    u_angle: _containers.RepeatedScalarFieldContainer[float]
    s_angle: _containers.RepeatedScalarFieldContainer[float]
    stroke_margin: _containers.RepeatedScalarFieldContainer[float]
    t1_condition: _containers.RepeatedScalarFieldContainer[float]
    min_transmission: _containers.RepeatedScalarFieldContainer[float]
    min_transmission_leg: _containers.RepeatedScalarFieldContainer[int]
    violations: _containers.RepeatedCompositeFieldContainer[Violation]
    violation_sample: _containers.RepeatedScalarFieldContainer[int]
    motor_torque: _containers.RepeatedScalarFieldContainer[float]
    motor_speed: _containers.RepeatedScalarFieldContainer[float]
    motor_position: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, t: _Optional[_Iterable[float]] = ..., slider_position: _Optional[_Iterable[float]] = ..., slider_velocity: _Optional[_Iterable[float]] = ..., slider_acceleration: _Optional[_Iterable[float]] = ..., force: _Optional[_Iterable[float]] = ..., f_a: _Optional[_Iterable[float]] = ..., f_b: _Optional[_Iterable[float]] = ..., normal: _Optional[_Iterable[float]] = ..., u_moment: _Optional[_Iterable[float]] = ..., friction_slider: _Optional[_Iterable[float]] = ..., friction_u_joint: _Optional[_Iterable[float]] = ..., friction_s_joint: _Optional[_Iterable[float]] = ..., friction_iterations: _Optional[_Iterable[int]] = ..., friction_change: _Optional[_Iterable[float]] = ..., friction_method: _Optional[_Iterable[str]] = ..., slider_inertia: _Optional[_Iterable[float]] = ..., link_inertia: _Optional[_Iterable[float]] = ..., platform: _Optional[_Iterable[float]] = ..., gravity: _Optional[_Iterable[float]] = ..., wrench: _Optional[_Iterable[float]] = ..., slider_friction: _Optional[_Iterable[float]] = ..., u_friction: _Optional[_Iterable[float]] = ..., s_friction: _Optional[_Iterable[float]] = ..., link_direction: _Optional[_Iterable[float]] = ..., link_angular_velocity: _Optional[_Iterable[float]] = ..., link_angular_acceleration: _Optional[_Iterable[float]] = ..., u_angle: _Optional[_Iterable[float]] = ..., s_angle: _Optional[_Iterable[float]] = ..., stroke_margin: _Optional[_Iterable[float]] = ..., t1_condition: _Optional[_Iterable[float]] = ..., min_transmission: _Optional[_Iterable[float]] = ..., min_transmission_leg: _Optional[_Iterable[int]] = ..., violations: _Optional[_Iterable[_Union[Violation, _Mapping]]] = ..., violation_sample: _Optional[_Iterable[int]] = ..., motor_torque: _Optional[_Iterable[float]] = ..., motor_speed: _Optional[_Iterable[float]] = ..., motor_position: _Optional[_Iterable[float]] = ...) -> None: ...

class Groups(_message.Message):
    __slots__ = ("groups",)
    GROUPS_FIELD_NUMBER: _ClassVar[int]
    groups: _containers.RepeatedScalarFieldContainer[str]
    def __init__(self, groups: _Optional[_Iterable[str]] = ...) -> None: ...

class SampleIn(_message.Message):
    __slots__ = ("t", "pose", "velocity", "acceleration", "wrench")
    T_FIELD_NUMBER: _ClassVar[int]
    POSE_FIELD_NUMBER: _ClassVar[int]
    VELOCITY_FIELD_NUMBER: _ClassVar[int]
    ACCELERATION_FIELD_NUMBER: _ClassVar[int]
    WRENCH_FIELD_NUMBER: _ClassVar[int]
    t: float
    pose: _containers.RepeatedScalarFieldContainer[float]
    velocity: _containers.RepeatedScalarFieldContainer[float]
    acceleration: _containers.RepeatedScalarFieldContainer[float]
    wrench: Wrench
    def __init__(self, t: _Optional[float] = ..., pose: _Optional[_Iterable[float]] = ..., velocity: _Optional[_Iterable[float]] = ..., acceleration: _Optional[_Iterable[float]] = ..., wrench: _Optional[_Union[Wrench, _Mapping]] = ...) -> None: ...

class EvaluateResponse(_message.Message):
    __slots__ = ("robot", "link_model", "friction", "link_inertia", "ok", "violation_count", "samples", "columns")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    LINK_MODEL_FIELD_NUMBER: _ClassVar[int]
    FRICTION_FIELD_NUMBER: _ClassVar[int]
    LINK_INERTIA_FIELD_NUMBER: _ClassVar[int]
    OK_FIELD_NUMBER: _ClassVar[int]
    VIOLATION_COUNT_FIELD_NUMBER: _ClassVar[int]
    SAMPLES_FIELD_NUMBER: _ClassVar[int]
    COLUMNS_FIELD_NUMBER: _ClassVar[int]
    robot: str
    link_model: LinkModel
    friction: bool
    link_inertia: bool
    ok: bool
    violation_count: int
    samples: _containers.RepeatedCompositeFieldContainer[SampleOut]
    columns: EvaluateColumns
    def __init__(self, robot: _Optional[str] = ..., link_model: _Optional[_Union[LinkModel, str]] = ..., friction: _Optional[bool] = ..., link_inertia: _Optional[bool] = ..., ok: _Optional[bool] = ..., violation_count: _Optional[int] = ..., samples: _Optional[_Iterable[_Union[SampleOut, _Mapping]]] = ..., columns: _Optional[_Union[EvaluateColumns, _Mapping]] = ...) -> None: ...

class SampleOut(_message.Message):
    __slots__ = ("t", "slider_position", "slider_velocity", "slider_acceleration", "force", "reactions", "friction", "contributions", "links", "u_angle", "s_angle", "stroke_margin", "singularity", "violations", "motor_torque", "motor_speed", "motor_position")
    T_FIELD_NUMBER: _ClassVar[int]
    SLIDER_POSITION_FIELD_NUMBER: _ClassVar[int]
    SLIDER_VELOCITY_FIELD_NUMBER: _ClassVar[int]
    SLIDER_ACCELERATION_FIELD_NUMBER: _ClassVar[int]
    FORCE_FIELD_NUMBER: _ClassVar[int]
    REACTIONS_FIELD_NUMBER: _ClassVar[int]
    FRICTION_FIELD_NUMBER: _ClassVar[int]
    CONTRIBUTIONS_FIELD_NUMBER: _ClassVar[int]
    LINKS_FIELD_NUMBER: _ClassVar[int]
    U_ANGLE_FIELD_NUMBER: _ClassVar[int]
    S_ANGLE_FIELD_NUMBER: _ClassVar[int]
    STROKE_MARGIN_FIELD_NUMBER: _ClassVar[int]
    SINGULARITY_FIELD_NUMBER: _ClassVar[int]
    VIOLATIONS_FIELD_NUMBER: _ClassVar[int]
    MOTOR_TORQUE_FIELD_NUMBER: _ClassVar[int]
    MOTOR_SPEED_FIELD_NUMBER: _ClassVar[int]
    MOTOR_POSITION_FIELD_NUMBER: _ClassVar[int]
    t: float
    slider_position: _containers.RepeatedScalarFieldContainer[float]
    slider_velocity: _containers.RepeatedScalarFieldContainer[float]
    slider_acceleration: _containers.RepeatedScalarFieldContainer[float]
    force: _containers.RepeatedScalarFieldContainer[float]
    reactions: Reactions
    friction: FrictionOut
    contributions: Contributions
    links: Links
    u_angle: _containers.RepeatedScalarFieldContainer[float]
    s_angle: _containers.RepeatedScalarFieldContainer[float]
    stroke_margin: _containers.RepeatedScalarFieldContainer[float]
    singularity: Singularity
    violations: _containers.RepeatedCompositeFieldContainer[Violation]
    motor_torque: _containers.RepeatedScalarFieldContainer[float]
    motor_speed: _containers.RepeatedScalarFieldContainer[float]
    motor_position: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, t: _Optional[float] = ..., slider_position: _Optional[_Iterable[float]] = ..., slider_velocity: _Optional[_Iterable[float]] = ..., slider_acceleration: _Optional[_Iterable[float]] = ..., force: _Optional[_Iterable[float]] = ..., reactions: _Optional[_Union[Reactions, _Mapping]] = ..., friction: _Optional[_Union[FrictionOut, _Mapping]] = ..., contributions: _Optional[_Union[Contributions, _Mapping]] = ..., links: _Optional[_Union[Links, _Mapping]] = ..., u_angle: _Optional[_Iterable[float]] = ..., s_angle: _Optional[_Iterable[float]] = ..., stroke_margin: _Optional[_Iterable[float]] = ..., singularity: _Optional[_Union[Singularity, _Mapping]] = ..., violations: _Optional[_Iterable[_Union[Violation, _Mapping]]] = ..., motor_torque: _Optional[_Iterable[float]] = ..., motor_speed: _Optional[_Iterable[float]] = ..., motor_position: _Optional[_Iterable[float]] = ...) -> None: ...

class Reactions(_message.Message):
    __slots__ = ("f_a", "f_b", "normal", "u_moment")
    F_A_FIELD_NUMBER: _ClassVar[int]
    F_B_FIELD_NUMBER: _ClassVar[int]
    NORMAL_FIELD_NUMBER: _ClassVar[int]
    U_MOMENT_FIELD_NUMBER: _ClassVar[int]
    f_a: _containers.RepeatedScalarFieldContainer[float]
    f_b: _containers.RepeatedScalarFieldContainer[float]
    normal: _containers.RepeatedScalarFieldContainer[float]
    u_moment: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, f_a: _Optional[_Iterable[float]] = ..., f_b: _Optional[_Iterable[float]] = ..., normal: _Optional[_Iterable[float]] = ..., u_moment: _Optional[_Iterable[float]] = ...) -> None: ...

class FrictionOut(_message.Message):
    __slots__ = ("slider", "u_joint", "s_joint", "iterations", "change", "method")
    SLIDER_FIELD_NUMBER: _ClassVar[int]
    U_JOINT_FIELD_NUMBER: _ClassVar[int]
    S_JOINT_FIELD_NUMBER: _ClassVar[int]
    ITERATIONS_FIELD_NUMBER: _ClassVar[int]
    CHANGE_FIELD_NUMBER: _ClassVar[int]
    METHOD_FIELD_NUMBER: _ClassVar[int]
    slider: _containers.RepeatedScalarFieldContainer[float]
    u_joint: _containers.RepeatedScalarFieldContainer[float]
    s_joint: _containers.RepeatedScalarFieldContainer[float]
    iterations: int
    change: float
    method: str
    def __init__(self, slider: _Optional[_Iterable[float]] = ..., u_joint: _Optional[_Iterable[float]] = ..., s_joint: _Optional[_Iterable[float]] = ..., iterations: _Optional[int] = ..., change: _Optional[float] = ..., method: _Optional[str] = ...) -> None: ...

class Contributions(_message.Message):
    __slots__ = ("slider_inertia", "link_inertia", "platform", "gravity", "wrench", "slider_friction", "u_friction", "s_friction")
    SLIDER_INERTIA_FIELD_NUMBER: _ClassVar[int]
    LINK_INERTIA_FIELD_NUMBER: _ClassVar[int]
    PLATFORM_FIELD_NUMBER: _ClassVar[int]
    GRAVITY_FIELD_NUMBER: _ClassVar[int]
    WRENCH_FIELD_NUMBER: _ClassVar[int]
    SLIDER_FRICTION_FIELD_NUMBER: _ClassVar[int]
    U_FRICTION_FIELD_NUMBER: _ClassVar[int]
    S_FRICTION_FIELD_NUMBER: _ClassVar[int]
    slider_inertia: _containers.RepeatedScalarFieldContainer[float]
    link_inertia: _containers.RepeatedScalarFieldContainer[float]
    platform: _containers.RepeatedScalarFieldContainer[float]
    gravity: _containers.RepeatedScalarFieldContainer[float]
    wrench: _containers.RepeatedScalarFieldContainer[float]
    slider_friction: _containers.RepeatedScalarFieldContainer[float]
    u_friction: _containers.RepeatedScalarFieldContainer[float]
    s_friction: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, slider_inertia: _Optional[_Iterable[float]] = ..., link_inertia: _Optional[_Iterable[float]] = ..., platform: _Optional[_Iterable[float]] = ..., gravity: _Optional[_Iterable[float]] = ..., wrench: _Optional[_Iterable[float]] = ..., slider_friction: _Optional[_Iterable[float]] = ..., u_friction: _Optional[_Iterable[float]] = ..., s_friction: _Optional[_Iterable[float]] = ...) -> None: ...

class Links(_message.Message):
    __slots__ = ("direction", "angular_velocity", "angular_acceleration")
    DIRECTION_FIELD_NUMBER: _ClassVar[int]
    ANGULAR_VELOCITY_FIELD_NUMBER: _ClassVar[int]
    ANGULAR_ACCELERATION_FIELD_NUMBER: _ClassVar[int]
    direction: _containers.RepeatedScalarFieldContainer[float]
    angular_velocity: _containers.RepeatedScalarFieldContainer[float]
    angular_acceleration: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, direction: _Optional[_Iterable[float]] = ..., angular_velocity: _Optional[_Iterable[float]] = ..., angular_acceleration: _Optional[_Iterable[float]] = ...) -> None: ...

class FkRequest(_message.Message):
    __slots__ = ("robot", "slider_position", "initial", "tolerance", "max_iterations")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    SLIDER_POSITION_FIELD_NUMBER: _ClassVar[int]
    INITIAL_FIELD_NUMBER: _ClassVar[int]
    TOLERANCE_FIELD_NUMBER: _ClassVar[int]
    MAX_ITERATIONS_FIELD_NUMBER: _ClassVar[int]
    robot: RobotRef
    slider_position: _containers.RepeatedScalarFieldContainer[float]
    initial: _containers.RepeatedScalarFieldContainer[float]
    tolerance: float
    max_iterations: int
    def __init__(self, robot: _Optional[_Union[RobotRef, _Mapping]] = ..., slider_position: _Optional[_Iterable[float]] = ..., initial: _Optional[_Iterable[float]] = ..., tolerance: _Optional[float] = ..., max_iterations: _Optional[int] = ...) -> None: ...

class FkResponse(_message.Message):
    __slots__ = ("robot", "pose", "iterations", "residual", "singularity")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    POSE_FIELD_NUMBER: _ClassVar[int]
    ITERATIONS_FIELD_NUMBER: _ClassVar[int]
    RESIDUAL_FIELD_NUMBER: _ClassVar[int]
    SINGULARITY_FIELD_NUMBER: _ClassVar[int]
    robot: str
    pose: _containers.RepeatedScalarFieldContainer[float]
    iterations: int
    residual: float
    singularity: Singularity
    def __init__(self, robot: _Optional[str] = ..., pose: _Optional[_Iterable[float]] = ..., iterations: _Optional[int] = ..., residual: _Optional[float] = ..., singularity: _Optional[_Union[Singularity, _Mapping]] = ...) -> None: ...

class Waypoint(_message.Message):
    __slots__ = ("pose", "move", "center", "normal", "turns", "radius_tolerance", "feed", "blend_tolerance", "dwell")
    POSE_FIELD_NUMBER: _ClassVar[int]
    MOVE_FIELD_NUMBER: _ClassVar[int]
    CENTER_FIELD_NUMBER: _ClassVar[int]
    NORMAL_FIELD_NUMBER: _ClassVar[int]
    TURNS_FIELD_NUMBER: _ClassVar[int]
    RADIUS_TOLERANCE_FIELD_NUMBER: _ClassVar[int]
    FEED_FIELD_NUMBER: _ClassVar[int]
    BLEND_TOLERANCE_FIELD_NUMBER: _ClassVar[int]
    DWELL_FIELD_NUMBER: _ClassVar[int]
    pose: _containers.RepeatedScalarFieldContainer[float]
    move: Move
    center: _containers.RepeatedScalarFieldContainer[float]
    normal: _containers.RepeatedScalarFieldContainer[float]
    turns: int
    radius_tolerance: float
    feed: float
    blend_tolerance: float
    dwell: float
    def __init__(self, pose: _Optional[_Iterable[float]] = ..., move: _Optional[_Union[Move, str]] = ..., center: _Optional[_Iterable[float]] = ..., normal: _Optional[_Iterable[float]] = ..., turns: _Optional[int] = ..., radius_tolerance: _Optional[float] = ..., feed: _Optional[float] = ..., blend_tolerance: _Optional[float] = ..., dwell: _Optional[float] = ...) -> None: ...

class PoseLimits(_message.Message):
    __slots__ = ("velocity", "acceleration", "jerk", "feed")
    VELOCITY_FIELD_NUMBER: _ClassVar[int]
    ACCELERATION_FIELD_NUMBER: _ClassVar[int]
    JERK_FIELD_NUMBER: _ClassVar[int]
    FEED_FIELD_NUMBER: _ClassVar[int]
    velocity: _containers.RepeatedScalarFieldContainer[float]
    acceleration: _containers.RepeatedScalarFieldContainer[float]
    jerk: _containers.RepeatedScalarFieldContainer[float]
    feed: float
    def __init__(self, velocity: _Optional[_Iterable[float]] = ..., acceleration: _Optional[_Iterable[float]] = ..., jerk: _Optional[_Iterable[float]] = ..., feed: _Optional[float] = ...) -> None: ...

class SliderLimits(_message.Message):
    __slots__ = ("velocity", "acceleration", "jerk", "force")
    VELOCITY_FIELD_NUMBER: _ClassVar[int]
    ACCELERATION_FIELD_NUMBER: _ClassVar[int]
    JERK_FIELD_NUMBER: _ClassVar[int]
    FORCE_FIELD_NUMBER: _ClassVar[int]
    velocity: float
    acceleration: float
    jerk: float
    force: float
    def __init__(self, velocity: _Optional[float] = ..., acceleration: _Optional[float] = ..., jerk: _Optional[float] = ..., force: _Optional[float] = ...) -> None: ...

class PlanRequest(_message.Message):
    __slots__ = ("robot", "waypoints", "limits", "slider_limits", "blend_tolerance", "sample_period", "on_violation", "link_model", "friction", "link_inertia", "wrench", "payload", "chunk_samples", "friction_tolerance", "timing", "gcode", "gcode_options", "include")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    WAYPOINTS_FIELD_NUMBER: _ClassVar[int]
    LIMITS_FIELD_NUMBER: _ClassVar[int]
    SLIDER_LIMITS_FIELD_NUMBER: _ClassVar[int]
    BLEND_TOLERANCE_FIELD_NUMBER: _ClassVar[int]
    SAMPLE_PERIOD_FIELD_NUMBER: _ClassVar[int]
    ON_VIOLATION_FIELD_NUMBER: _ClassVar[int]
    LINK_MODEL_FIELD_NUMBER: _ClassVar[int]
    FRICTION_FIELD_NUMBER: _ClassVar[int]
    LINK_INERTIA_FIELD_NUMBER: _ClassVar[int]
    WRENCH_FIELD_NUMBER: _ClassVar[int]
    PAYLOAD_FIELD_NUMBER: _ClassVar[int]
    CHUNK_SAMPLES_FIELD_NUMBER: _ClassVar[int]
    FRICTION_TOLERANCE_FIELD_NUMBER: _ClassVar[int]
    TIMING_FIELD_NUMBER: _ClassVar[int]
    GCODE_FIELD_NUMBER: _ClassVar[int]
    GCODE_OPTIONS_FIELD_NUMBER: _ClassVar[int]
    INCLUDE_FIELD_NUMBER: _ClassVar[int]
    robot: RobotRef
    waypoints: _containers.RepeatedCompositeFieldContainer[Waypoint]
    limits: PoseLimits
    slider_limits: SliderLimits
    blend_tolerance: float
    sample_period: float
    on_violation: OnViolation
    link_model: LinkModel
    friction: bool
    link_inertia: bool
    wrench: Wrench
    payload: Body
    chunk_samples: int
    friction_tolerance: float
    timing: Timing
    gcode: str
    gcode_options: GcodeOptions
    include: Groups
    def __init__(self, robot: _Optional[_Union[RobotRef, _Mapping]] = ..., waypoints: _Optional[_Iterable[_Union[Waypoint, _Mapping]]] = ..., limits: _Optional[_Union[PoseLimits, _Mapping]] = ..., slider_limits: _Optional[_Union[SliderLimits, _Mapping]] = ..., blend_tolerance: _Optional[float] = ..., sample_period: _Optional[float] = ..., on_violation: _Optional[_Union[OnViolation, str]] = ..., link_model: _Optional[_Union[LinkModel, str]] = ..., friction: _Optional[bool] = ..., link_inertia: _Optional[bool] = ..., wrench: _Optional[_Union[Wrench, _Mapping]] = ..., payload: _Optional[_Union[Body, _Mapping]] = ..., chunk_samples: _Optional[int] = ..., friction_tolerance: _Optional[float] = ..., timing: _Optional[_Union[Timing, str]] = ..., gcode: _Optional[str] = ..., gcode_options: _Optional[_Union[GcodeOptions, _Mapping]] = ..., include: _Optional[_Union[Groups, _Mapping]] = ...) -> None: ...

class SampleColumns(_message.Message):
    __slots__ = ("first_index", "t", "pose", "velocity", "acceleration", "slider_position", "slider_velocity", "slider_acceleration", "force", "motor_torque", "motor_speed", "motor_position")
    FIRST_INDEX_FIELD_NUMBER: _ClassVar[int]
    T_FIELD_NUMBER: _ClassVar[int]
    POSE_FIELD_NUMBER: _ClassVar[int]
    VELOCITY_FIELD_NUMBER: _ClassVar[int]
    ACCELERATION_FIELD_NUMBER: _ClassVar[int]
    SLIDER_POSITION_FIELD_NUMBER: _ClassVar[int]
    SLIDER_VELOCITY_FIELD_NUMBER: _ClassVar[int]
    SLIDER_ACCELERATION_FIELD_NUMBER: _ClassVar[int]
    FORCE_FIELD_NUMBER: _ClassVar[int]
    MOTOR_TORQUE_FIELD_NUMBER: _ClassVar[int]
    MOTOR_SPEED_FIELD_NUMBER: _ClassVar[int]
    MOTOR_POSITION_FIELD_NUMBER: _ClassVar[int]
    first_index: int
    t: _containers.RepeatedScalarFieldContainer[float]
    pose: _containers.RepeatedScalarFieldContainer[float]
    velocity: _containers.RepeatedScalarFieldContainer[float]
    acceleration: _containers.RepeatedScalarFieldContainer[float]
    slider_position: _containers.RepeatedScalarFieldContainer[float]
    slider_velocity: _containers.RepeatedScalarFieldContainer[float]
    slider_acceleration: _containers.RepeatedScalarFieldContainer[float]
    force: _containers.RepeatedScalarFieldContainer[float]
    motor_torque: _containers.RepeatedScalarFieldContainer[float]
    motor_speed: _containers.RepeatedScalarFieldContainer[float]
    motor_position: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, first_index: _Optional[int] = ..., t: _Optional[_Iterable[float]] = ..., pose: _Optional[_Iterable[float]] = ..., velocity: _Optional[_Iterable[float]] = ..., acceleration: _Optional[_Iterable[float]] = ..., slider_position: _Optional[_Iterable[float]] = ..., slider_velocity: _Optional[_Iterable[float]] = ..., slider_acceleration: _Optional[_Iterable[float]] = ..., force: _Optional[_Iterable[float]] = ..., motor_torque: _Optional[_Iterable[float]] = ..., motor_speed: _Optional[_Iterable[float]] = ..., motor_position: _Optional[_Iterable[float]] = ...) -> None: ...

class PlanViolation(_message.Message):
    __slots__ = ("kind", "leg", "first_time", "worst_time", "worst_value", "limit", "limit_source")
    KIND_FIELD_NUMBER: _ClassVar[int]
    LEG_FIELD_NUMBER: _ClassVar[int]
    FIRST_TIME_FIELD_NUMBER: _ClassVar[int]
    WORST_TIME_FIELD_NUMBER: _ClassVar[int]
    WORST_VALUE_FIELD_NUMBER: _ClassVar[int]
    LIMIT_FIELD_NUMBER: _ClassVar[int]
    LIMIT_SOURCE_FIELD_NUMBER: _ClassVar[int]
    kind: str
    leg: int
    first_time: float
    worst_time: float
    worst_value: float
    limit: float
    limit_source: str
    def __init__(self, kind: _Optional[str] = ..., leg: _Optional[int] = ..., first_time: _Optional[float] = ..., worst_time: _Optional[float] = ..., worst_value: _Optional[float] = ..., limit: _Optional[float] = ..., limit_source: _Optional[str] = ...) -> None: ...

class PlanChecks(_message.Message):
    __slots__ = ("ok", "violations", "peak_slider_speed", "peak_force", "min_stroke_margin", "max_condition")
    OK_FIELD_NUMBER: _ClassVar[int]
    VIOLATIONS_FIELD_NUMBER: _ClassVar[int]
    PEAK_SLIDER_SPEED_FIELD_NUMBER: _ClassVar[int]
    PEAK_FORCE_FIELD_NUMBER: _ClassVar[int]
    MIN_STROKE_MARGIN_FIELD_NUMBER: _ClassVar[int]
    MAX_CONDITION_FIELD_NUMBER: _ClassVar[int]
    ok: bool
    violations: _containers.RepeatedCompositeFieldContainer[PlanViolation]
    peak_slider_speed: _containers.RepeatedScalarFieldContainer[float]
    peak_force: _containers.RepeatedScalarFieldContainer[float]
    min_stroke_margin: _containers.RepeatedScalarFieldContainer[float]
    max_condition: float
    def __init__(self, ok: _Optional[bool] = ..., violations: _Optional[_Iterable[_Union[PlanViolation, _Mapping]]] = ..., peak_slider_speed: _Optional[_Iterable[float]] = ..., peak_force: _Optional[_Iterable[float]] = ..., min_stroke_margin: _Optional[_Iterable[float]] = ..., max_condition: _Optional[float] = ...) -> None: ...

class PlanTrajectory(_message.Message):
    __slots__ = ("pieces_json", "time_scale")
    PIECES_JSON_FIELD_NUMBER: _ClassVar[int]
    TIME_SCALE_FIELD_NUMBER: _ClassVar[int]
    pieces_json: str
    time_scale: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, pieces_json: _Optional[str] = ..., time_scale: _Optional[_Iterable[float]] = ...) -> None: ...

class PlanResponse(_message.Message):
    __slots__ = ("robot", "duration", "sample_period", "sample_count", "samples", "checks", "trajectory", "timing", "warnings", "blocks")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    DURATION_FIELD_NUMBER: _ClassVar[int]
    SAMPLE_PERIOD_FIELD_NUMBER: _ClassVar[int]
    SAMPLE_COUNT_FIELD_NUMBER: _ClassVar[int]
    SAMPLES_FIELD_NUMBER: _ClassVar[int]
    CHECKS_FIELD_NUMBER: _ClassVar[int]
    TRAJECTORY_FIELD_NUMBER: _ClassVar[int]
    TIMING_FIELD_NUMBER: _ClassVar[int]
    WARNINGS_FIELD_NUMBER: _ClassVar[int]
    BLOCKS_FIELD_NUMBER: _ClassVar[int]
    robot: str
    duration: float
    sample_period: float
    sample_count: int
    samples: SampleColumns
    checks: PlanChecks
    trajectory: PlanTrajectory
    timing: Timing
    warnings: _containers.RepeatedCompositeFieldContainer[PlanWarning]
    blocks: _containers.RepeatedCompositeFieldContainer[Block]
    def __init__(self, robot: _Optional[str] = ..., duration: _Optional[float] = ..., sample_period: _Optional[float] = ..., sample_count: _Optional[int] = ..., samples: _Optional[_Union[SampleColumns, _Mapping]] = ..., checks: _Optional[_Union[PlanChecks, _Mapping]] = ..., trajectory: _Optional[_Union[PlanTrajectory, _Mapping]] = ..., timing: _Optional[_Union[Timing, str]] = ..., warnings: _Optional[_Iterable[_Union[PlanWarning, _Mapping]]] = ..., blocks: _Optional[_Iterable[_Union[Block, _Mapping]]] = ...) -> None: ...

class PlanWarning(_message.Message):
    __slots__ = ("code", "field", "message", "line", "column", "count")
    CODE_FIELD_NUMBER: _ClassVar[int]
    FIELD_FIELD_NUMBER: _ClassVar[int]
    MESSAGE_FIELD_NUMBER: _ClassVar[int]
    LINE_FIELD_NUMBER: _ClassVar[int]
    COLUMN_FIELD_NUMBER: _ClassVar[int]
    COUNT_FIELD_NUMBER: _ClassVar[int]
    code: str
    field: str
    message: str
    line: int
    column: int
    count: int
    def __init__(self, code: _Optional[str] = ..., field: _Optional[str] = ..., message: _Optional[str] = ..., line: _Optional[int] = ..., column: _Optional[int] = ..., count: _Optional[int] = ...) -> None: ...

class PlanHeader(_message.Message):
    __slots__ = ("robot", "duration", "sample_period", "sample_count", "checks", "trajectory", "timing", "warnings", "blocks")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    DURATION_FIELD_NUMBER: _ClassVar[int]
    SAMPLE_PERIOD_FIELD_NUMBER: _ClassVar[int]
    SAMPLE_COUNT_FIELD_NUMBER: _ClassVar[int]
    CHECKS_FIELD_NUMBER: _ClassVar[int]
    TRAJECTORY_FIELD_NUMBER: _ClassVar[int]
    TIMING_FIELD_NUMBER: _ClassVar[int]
    WARNINGS_FIELD_NUMBER: _ClassVar[int]
    BLOCKS_FIELD_NUMBER: _ClassVar[int]
    robot: str
    duration: float
    sample_period: float
    sample_count: int
    checks: PlanChecks
    trajectory: PlanTrajectory
    timing: Timing
    warnings: _containers.RepeatedCompositeFieldContainer[PlanWarning]
    blocks: _containers.RepeatedCompositeFieldContainer[Block]
    def __init__(self, robot: _Optional[str] = ..., duration: _Optional[float] = ..., sample_period: _Optional[float] = ..., sample_count: _Optional[int] = ..., checks: _Optional[_Union[PlanChecks, _Mapping]] = ..., trajectory: _Optional[_Union[PlanTrajectory, _Mapping]] = ..., timing: _Optional[_Union[Timing, str]] = ..., warnings: _Optional[_Iterable[_Union[PlanWarning, _Mapping]]] = ..., blocks: _Optional[_Iterable[_Union[Block, _Mapping]]] = ...) -> None: ...

class PlanChunk(_message.Message):
    __slots__ = ("header", "samples")
    HEADER_FIELD_NUMBER: _ClassVar[int]
    SAMPLES_FIELD_NUMBER: _ClassVar[int]
    header: PlanHeader
    samples: SampleColumns
    def __init__(self, header: _Optional[_Union[PlanHeader, _Mapping]] = ..., samples: _Optional[_Union[SampleColumns, _Mapping]] = ...) -> None: ...

class GcodeOptions(_message.Message):
    __slots__ = ("units", "start", "work_origin", "angles", "rapid", "plain_g64_tolerance", "work_rotation")
    UNITS_FIELD_NUMBER: _ClassVar[int]
    START_FIELD_NUMBER: _ClassVar[int]
    WORK_ORIGIN_FIELD_NUMBER: _ClassVar[int]
    ANGLES_FIELD_NUMBER: _ClassVar[int]
    RAPID_FIELD_NUMBER: _ClassVar[int]
    PLAIN_G64_TOLERANCE_FIELD_NUMBER: _ClassVar[int]
    WORK_ROTATION_FIELD_NUMBER: _ClassVar[int]
    units: GcodeUnits
    start: _containers.RepeatedScalarFieldContainer[float]
    work_origin: _containers.RepeatedScalarFieldContainer[float]
    angles: GcodeAngles
    rapid: GcodeRapid
    plain_g64_tolerance: float
    work_rotation: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, units: _Optional[_Union[GcodeUnits, str]] = ..., start: _Optional[_Iterable[float]] = ..., work_origin: _Optional[_Iterable[float]] = ..., angles: _Optional[_Union[GcodeAngles, str]] = ..., rapid: _Optional[_Union[GcodeRapid, str]] = ..., plain_g64_tolerance: _Optional[float] = ..., work_rotation: _Optional[_Iterable[float]] = ...) -> None: ...

class TranslateGcodeRequest(_message.Message):
    __slots__ = ("robot", "gcode", "gcode_options")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    GCODE_FIELD_NUMBER: _ClassVar[int]
    GCODE_OPTIONS_FIELD_NUMBER: _ClassVar[int]
    robot: RobotRef
    gcode: str
    gcode_options: GcodeOptions
    def __init__(self, robot: _Optional[_Union[RobotRef, _Mapping]] = ..., gcode: _Optional[str] = ..., gcode_options: _Optional[_Union[GcodeOptions, _Mapping]] = ...) -> None: ...

class GcodeWarning(_message.Message):
    __slots__ = ("code", "line", "column", "count", "message")
    CODE_FIELD_NUMBER: _ClassVar[int]
    LINE_FIELD_NUMBER: _ClassVar[int]
    COLUMN_FIELD_NUMBER: _ClassVar[int]
    COUNT_FIELD_NUMBER: _ClassVar[int]
    MESSAGE_FIELD_NUMBER: _ClassVar[int]
    code: str
    line: int
    column: int
    count: int
    message: str
    def __init__(self, code: _Optional[str] = ..., line: _Optional[int] = ..., column: _Optional[int] = ..., count: _Optional[int] = ..., message: _Optional[str] = ...) -> None: ...

class SourceEntry(_message.Message):
    __slots__ = ("waypoint", "line", "n", "kind", "seconds")
    WAYPOINT_FIELD_NUMBER: _ClassVar[int]
    LINE_FIELD_NUMBER: _ClassVar[int]
    N_FIELD_NUMBER: _ClassVar[int]
    KIND_FIELD_NUMBER: _ClassVar[int]
    SECONDS_FIELD_NUMBER: _ClassVar[int]
    waypoint: int
    line: int
    n: float
    kind: str
    seconds: float
    def __init__(self, waypoint: _Optional[int] = ..., line: _Optional[int] = ..., n: _Optional[float] = ..., kind: _Optional[str] = ..., seconds: _Optional[float] = ...) -> None: ...

class TranslateGcodeResponse(_message.Message):
    __slots__ = ("waypoints", "warnings", "source_map", "work_rotation")
    WAYPOINTS_FIELD_NUMBER: _ClassVar[int]
    WARNINGS_FIELD_NUMBER: _ClassVar[int]
    SOURCE_MAP_FIELD_NUMBER: _ClassVar[int]
    WORK_ROTATION_FIELD_NUMBER: _ClassVar[int]
    waypoints: _containers.RepeatedCompositeFieldContainer[Waypoint]
    warnings: _containers.RepeatedCompositeFieldContainer[GcodeWarning]
    source_map: _containers.RepeatedCompositeFieldContainer[SourceEntry]
    work_rotation: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, waypoints: _Optional[_Iterable[_Union[Waypoint, _Mapping]]] = ..., warnings: _Optional[_Iterable[_Union[GcodeWarning, _Mapping]]] = ..., source_map: _Optional[_Iterable[_Union[SourceEntry, _Mapping]]] = ..., work_rotation: _Optional[_Iterable[float]] = ...) -> None: ...

class Block(_message.Message):
    __slots__ = ("line", "n", "t_start", "t_end")
    LINE_FIELD_NUMBER: _ClassVar[int]
    N_FIELD_NUMBER: _ClassVar[int]
    T_START_FIELD_NUMBER: _ClassVar[int]
    T_END_FIELD_NUMBER: _ClassVar[int]
    line: int
    n: float
    t_start: float
    t_end: float
    def __init__(self, line: _Optional[int] = ..., n: _Optional[float] = ..., t_start: _Optional[float] = ..., t_end: _Optional[float] = ...) -> None: ...

class CapacityRequest(_message.Message):
    __slots__ = ("robot", "link_model", "friction", "link_inertia", "payload", "friction_tolerance", "reference")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    LINK_MODEL_FIELD_NUMBER: _ClassVar[int]
    FRICTION_FIELD_NUMBER: _ClassVar[int]
    LINK_INERTIA_FIELD_NUMBER: _ClassVar[int]
    PAYLOAD_FIELD_NUMBER: _ClassVar[int]
    FRICTION_TOLERANCE_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FIELD_NUMBER: _ClassVar[int]
    robot: RobotRef
    link_model: LinkModel
    friction: bool
    link_inertia: bool
    payload: Body
    friction_tolerance: float
    reference: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, robot: _Optional[_Union[RobotRef, _Mapping]] = ..., link_model: _Optional[_Union[LinkModel, str]] = ..., friction: _Optional[bool] = ..., link_inertia: _Optional[bool] = ..., payload: _Optional[_Union[Body, _Mapping]] = ..., friction_tolerance: _Optional[float] = ..., reference: _Optional[_Iterable[float]] = ...) -> None: ...

class CapacityBound(_message.Message):
    __slots__ = ("value", "limit", "leg")
    VALUE_FIELD_NUMBER: _ClassVar[int]
    LIMIT_FIELD_NUMBER: _ClassVar[int]
    LEG_FIELD_NUMBER: _ClassVar[int]
    value: float
    limit: str
    leg: int
    def __init__(self, value: _Optional[float] = ..., limit: _Optional[str] = ..., leg: _Optional[int] = ...) -> None: ...

class CapacityRange(_message.Message):
    __slots__ = ("plus", "minus")
    PLUS_FIELD_NUMBER: _ClassVar[int]
    MINUS_FIELD_NUMBER: _ClassVar[int]
    plus: CapacityBound
    minus: CapacityBound
    def __init__(self, plus: _Optional[_Union[CapacityBound, _Mapping]] = ..., minus: _Optional[_Union[CapacityBound, _Mapping]] = ...) -> None: ...

class CapacityResponse(_message.Message):
    __slots__ = ("robot", "reference", "payload_mass", "holding_force", "travel", "speed", "acceleration", "load_mass", "load_force", "load_moment")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FIELD_NUMBER: _ClassVar[int]
    PAYLOAD_MASS_FIELD_NUMBER: _ClassVar[int]
    HOLDING_FORCE_FIELD_NUMBER: _ClassVar[int]
    TRAVEL_FIELD_NUMBER: _ClassVar[int]
    SPEED_FIELD_NUMBER: _ClassVar[int]
    ACCELERATION_FIELD_NUMBER: _ClassVar[int]
    LOAD_MASS_FIELD_NUMBER: _ClassVar[int]
    LOAD_FORCE_FIELD_NUMBER: _ClassVar[int]
    LOAD_MOMENT_FIELD_NUMBER: _ClassVar[int]
    robot: str
    reference: _containers.RepeatedScalarFieldContainer[float]
    payload_mass: float
    holding_force: _containers.RepeatedScalarFieldContainer[float]
    travel: _containers.RepeatedCompositeFieldContainer[CapacityRange]
    speed: _containers.RepeatedCompositeFieldContainer[CapacityBound]
    acceleration: _containers.RepeatedCompositeFieldContainer[CapacityRange]
    load_mass: CapacityBound
    load_force: _containers.RepeatedCompositeFieldContainer[CapacityRange]
    load_moment: _containers.RepeatedCompositeFieldContainer[CapacityRange]
    def __init__(self, robot: _Optional[str] = ..., reference: _Optional[_Iterable[float]] = ..., payload_mass: _Optional[float] = ..., holding_force: _Optional[_Iterable[float]] = ..., travel: _Optional[_Iterable[_Union[CapacityRange, _Mapping]]] = ..., speed: _Optional[_Iterable[_Union[CapacityBound, _Mapping]]] = ..., acceleration: _Optional[_Iterable[_Union[CapacityRange, _Mapping]]] = ..., load_mass: _Optional[_Union[CapacityBound, _Mapping]] = ..., load_force: _Optional[_Iterable[_Union[CapacityRange, _Mapping]]] = ..., load_moment: _Optional[_Iterable[_Union[CapacityRange, _Mapping]]] = ...) -> None: ...

class GridAxis(_message.Message):
    __slots__ = ("min", "max", "step")
    MIN_FIELD_NUMBER: _ClassVar[int]
    MAX_FIELD_NUMBER: _ClassVar[int]
    STEP_FIELD_NUMBER: _ClassVar[int]
    min: float
    max: float
    step: float
    def __init__(self, min: _Optional[float] = ..., max: _Optional[float] = ..., step: _Optional[float] = ...) -> None: ...

class WorkspaceGrid(_message.Message):
    __slots__ = ("kind", "x", "y", "z", "height", "tilt", "azimuth")
    KIND_FIELD_NUMBER: _ClassVar[int]
    X_FIELD_NUMBER: _ClassVar[int]
    Y_FIELD_NUMBER: _ClassVar[int]
    Z_FIELD_NUMBER: _ClassVar[int]
    HEIGHT_FIELD_NUMBER: _ClassVar[int]
    TILT_FIELD_NUMBER: _ClassVar[int]
    AZIMUTH_FIELD_NUMBER: _ClassVar[int]
    kind: GridKind
    x: GridAxis
    y: GridAxis
    z: GridAxis
    height: float
    tilt: GridAxis
    azimuth: GridAxis
    def __init__(self, kind: _Optional[_Union[GridKind, str]] = ..., x: _Optional[_Union[GridAxis, _Mapping]] = ..., y: _Optional[_Union[GridAxis, _Mapping]] = ..., z: _Optional[_Union[GridAxis, _Mapping]] = ..., height: _Optional[float] = ..., tilt: _Optional[_Union[GridAxis, _Mapping]] = ..., azimuth: _Optional[_Union[GridAxis, _Mapping]] = ...) -> None: ...

class WorkspaceRequest(_message.Message):
    __slots__ = ("robot", "link_model", "friction", "link_inertia", "payload", "friction_tolerance", "reference", "grid", "heatmap", "points")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    LINK_MODEL_FIELD_NUMBER: _ClassVar[int]
    FRICTION_FIELD_NUMBER: _ClassVar[int]
    LINK_INERTIA_FIELD_NUMBER: _ClassVar[int]
    PAYLOAD_FIELD_NUMBER: _ClassVar[int]
    FRICTION_TOLERANCE_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FIELD_NUMBER: _ClassVar[int]
    GRID_FIELD_NUMBER: _ClassVar[int]
    HEATMAP_FIELD_NUMBER: _ClassVar[int]
    POINTS_FIELD_NUMBER: _ClassVar[int]
    robot: RobotRef
    link_model: LinkModel
    friction: bool
    link_inertia: bool
    payload: Body
    friction_tolerance: float
    reference: _containers.RepeatedScalarFieldContainer[float]
    grid: WorkspaceGrid
    heatmap: HeatValue
    points: bool
    def __init__(self, robot: _Optional[_Union[RobotRef, _Mapping]] = ..., link_model: _Optional[_Union[LinkModel, str]] = ..., friction: _Optional[bool] = ..., link_inertia: _Optional[bool] = ..., payload: _Optional[_Union[Body, _Mapping]] = ..., friction_tolerance: _Optional[float] = ..., reference: _Optional[_Iterable[float]] = ..., grid: _Optional[_Union[WorkspaceGrid, _Mapping]] = ..., heatmap: _Optional[_Union[HeatValue, str]] = ..., points: _Optional[bool] = ...) -> None: ...

class WorkspaceExtent(_message.Message):
    __slots__ = ("size", "limited_by")
    SIZE_FIELD_NUMBER: _ClassVar[int]
    LIMITED_BY_FIELD_NUMBER: _ClassVar[int]
    size: float
    limited_by: str
    def __init__(self, size: _Optional[float] = ..., limited_by: _Optional[str] = ...) -> None: ...

class WorkspaceSummary(_message.Message):
    __slots__ = ("points", "reachable", "area", "volume", "cube", "cylinder", "cone")
    POINTS_FIELD_NUMBER: _ClassVar[int]
    REACHABLE_FIELD_NUMBER: _ClassVar[int]
    AREA_FIELD_NUMBER: _ClassVar[int]
    VOLUME_FIELD_NUMBER: _ClassVar[int]
    CUBE_FIELD_NUMBER: _ClassVar[int]
    CYLINDER_FIELD_NUMBER: _ClassVar[int]
    CONE_FIELD_NUMBER: _ClassVar[int]
    points: int
    reachable: int
    area: float
    volume: float
    cube: WorkspaceExtent
    cylinder: WorkspaceExtent
    cone: WorkspaceExtent
    def __init__(self, points: _Optional[int] = ..., reachable: _Optional[int] = ..., area: _Optional[float] = ..., volume: _Optional[float] = ..., cube: _Optional[_Union[WorkspaceExtent, _Mapping]] = ..., cylinder: _Optional[_Union[WorkspaceExtent, _Mapping]] = ..., cone: _Optional[_Union[WorkspaceExtent, _Mapping]] = ...) -> None: ...

class WorkspacePoints(_message.Message):
    __slots__ = ("pose", "reachable", "limit", "leg", "stroke_margin", "joint_angle", "t1_condition", "force_ratio")
    POSE_FIELD_NUMBER: _ClassVar[int]
    REACHABLE_FIELD_NUMBER: _ClassVar[int]
    LIMIT_FIELD_NUMBER: _ClassVar[int]
    LEG_FIELD_NUMBER: _ClassVar[int]
    STROKE_MARGIN_FIELD_NUMBER: _ClassVar[int]
    JOINT_ANGLE_FIELD_NUMBER: _ClassVar[int]
    T1_CONDITION_FIELD_NUMBER: _ClassVar[int]
    FORCE_RATIO_FIELD_NUMBER: _ClassVar[int]
    pose: _containers.RepeatedScalarFieldContainer[float]
    reachable: _containers.RepeatedScalarFieldContainer[bool]
    limit: _containers.RepeatedScalarFieldContainer[str]
    leg: _containers.RepeatedScalarFieldContainer[int]
    stroke_margin: _containers.RepeatedScalarFieldContainer[float]
    joint_angle: _containers.RepeatedScalarFieldContainer[float]
    t1_condition: _containers.RepeatedScalarFieldContainer[float]
    force_ratio: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, pose: _Optional[_Iterable[float]] = ..., reachable: _Optional[_Iterable[bool]] = ..., limit: _Optional[_Iterable[str]] = ..., leg: _Optional[_Iterable[int]] = ..., stroke_margin: _Optional[_Iterable[float]] = ..., joint_angle: _Optional[_Iterable[float]] = ..., t1_condition: _Optional[_Iterable[float]] = ..., force_ratio: _Optional[_Iterable[float]] = ...) -> None: ...

class WorkspaceResponse(_message.Message):
    __slots__ = ("robot", "reference", "kind", "dims", "summary", "points", "svg")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    REFERENCE_FIELD_NUMBER: _ClassVar[int]
    KIND_FIELD_NUMBER: _ClassVar[int]
    DIMS_FIELD_NUMBER: _ClassVar[int]
    SUMMARY_FIELD_NUMBER: _ClassVar[int]
    POINTS_FIELD_NUMBER: _ClassVar[int]
    SVG_FIELD_NUMBER: _ClassVar[int]
    robot: str
    reference: _containers.RepeatedScalarFieldContainer[float]
    kind: GridKind
    dims: _containers.RepeatedScalarFieldContainer[int]
    summary: WorkspaceSummary
    points: WorkspacePoints
    svg: str
    def __init__(self, robot: _Optional[str] = ..., reference: _Optional[_Iterable[float]] = ..., kind: _Optional[_Union[GridKind, str]] = ..., dims: _Optional[_Iterable[int]] = ..., summary: _Optional[_Union[WorkspaceSummary, _Mapping]] = ..., points: _Optional[_Union[WorkspacePoints, _Mapping]] = ..., svg: _Optional[str] = ...) -> None: ...

class CalibrationPoint(_message.Message):
    __slots__ = ("target", "position")
    TARGET_FIELD_NUMBER: _ClassVar[int]
    POSITION_FIELD_NUMBER: _ClassVar[int]
    target: _containers.RepeatedScalarFieldContainer[float]
    position: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, target: _Optional[_Iterable[float]] = ..., position: _Optional[_Iterable[float]] = ...) -> None: ...

class BallBar(_message.Message):
    __slots__ = ("base", "platform", "length")
    BASE_FIELD_NUMBER: _ClassVar[int]
    PLATFORM_FIELD_NUMBER: _ClassVar[int]
    LENGTH_FIELD_NUMBER: _ClassVar[int]
    base: _containers.RepeatedScalarFieldContainer[float]
    platform: _containers.RepeatedScalarFieldContainer[float]
    length: float
    def __init__(self, base: _Optional[_Iterable[float]] = ..., platform: _Optional[_Iterable[float]] = ..., length: _Optional[float] = ...) -> None: ...

class CalibrationMeasurement(_message.Message):
    __slots__ = ("slider_position", "pose", "points", "ball_bar")
    SLIDER_POSITION_FIELD_NUMBER: _ClassVar[int]
    POSE_FIELD_NUMBER: _ClassVar[int]
    POINTS_FIELD_NUMBER: _ClassVar[int]
    BALL_BAR_FIELD_NUMBER: _ClassVar[int]
    slider_position: _containers.RepeatedScalarFieldContainer[float]
    pose: _containers.RepeatedScalarFieldContainer[float]
    points: _containers.RepeatedCompositeFieldContainer[CalibrationPoint]
    ball_bar: BallBar
    def __init__(self, slider_position: _Optional[_Iterable[float]] = ..., pose: _Optional[_Iterable[float]] = ..., points: _Optional[_Iterable[_Union[CalibrationPoint, _Mapping]]] = ..., ball_bar: _Optional[_Union[BallBar, _Mapping]] = ...) -> None: ...

class CalibrationNoise(_message.Message):
    __slots__ = ("position", "orientation", "length", "slider")
    POSITION_FIELD_NUMBER: _ClassVar[int]
    ORIENTATION_FIELD_NUMBER: _ClassVar[int]
    LENGTH_FIELD_NUMBER: _ClassVar[int]
    SLIDER_FIELD_NUMBER: _ClassVar[int]
    position: float
    orientation: float
    length: float
    slider: float
    def __init__(self, position: _Optional[float] = ..., orientation: _Optional[float] = ..., length: _Optional[float] = ..., slider: _Optional[float] = ...) -> None: ...

class CalibrateRequest(_message.Message):
    __slots__ = ("robot", "measurements", "noise", "validation", "parameters", "name", "max_iterations")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    MEASUREMENTS_FIELD_NUMBER: _ClassVar[int]
    NOISE_FIELD_NUMBER: _ClassVar[int]
    VALIDATION_FIELD_NUMBER: _ClassVar[int]
    PARAMETERS_FIELD_NUMBER: _ClassVar[int]
    NAME_FIELD_NUMBER: _ClassVar[int]
    MAX_ITERATIONS_FIELD_NUMBER: _ClassVar[int]
    robot: RobotRef
    measurements: _containers.RepeatedCompositeFieldContainer[CalibrationMeasurement]
    noise: CalibrationNoise
    validation: _containers.RepeatedCompositeFieldContainer[CalibrationMeasurement]
    parameters: _containers.RepeatedScalarFieldContainer[CalibrationGroup]
    name: str
    max_iterations: int
    def __init__(self, robot: _Optional[_Union[RobotRef, _Mapping]] = ..., measurements: _Optional[_Iterable[_Union[CalibrationMeasurement, _Mapping]]] = ..., noise: _Optional[_Union[CalibrationNoise, _Mapping]] = ..., validation: _Optional[_Iterable[_Union[CalibrationMeasurement, _Mapping]]] = ..., parameters: _Optional[_Iterable[_Union[CalibrationGroup, str]]] = ..., name: _Optional[str] = ..., max_iterations: _Optional[int] = ...) -> None: ...

class CalibrationParameter(_message.Message):
    __slots__ = ("name", "unit", "nominal", "calibrated", "std", "identifiable", "fitted")
    NAME_FIELD_NUMBER: _ClassVar[int]
    UNIT_FIELD_NUMBER: _ClassVar[int]
    NOMINAL_FIELD_NUMBER: _ClassVar[int]
    CALIBRATED_FIELD_NUMBER: _ClassVar[int]
    STD_FIELD_NUMBER: _ClassVar[int]
    IDENTIFIABLE_FIELD_NUMBER: _ClassVar[int]
    FITTED_FIELD_NUMBER: _ClassVar[int]
    name: str
    unit: str
    nominal: float
    calibrated: float
    std: float
    identifiable: bool
    fitted: bool
    def __init__(self, name: _Optional[str] = ..., unit: _Optional[str] = ..., nominal: _Optional[float] = ..., calibrated: _Optional[float] = ..., std: _Optional[float] = ..., identifiable: _Optional[bool] = ..., fitted: _Optional[bool] = ...) -> None: ...

class ErrorStats(_message.Message):
    __slots__ = ("rms", "max", "count")
    RMS_FIELD_NUMBER: _ClassVar[int]
    MAX_FIELD_NUMBER: _ClassVar[int]
    COUNT_FIELD_NUMBER: _ClassVar[int]
    rms: float
    max: float
    count: int
    def __init__(self, rms: _Optional[float] = ..., max: _Optional[float] = ..., count: _Optional[int] = ...) -> None: ...

class CalibrationErrors(_message.Message):
    __slots__ = ("position", "orientation", "point", "ball_bar", "per_measurement")
    POSITION_FIELD_NUMBER: _ClassVar[int]
    ORIENTATION_FIELD_NUMBER: _ClassVar[int]
    POINT_FIELD_NUMBER: _ClassVar[int]
    BALL_BAR_FIELD_NUMBER: _ClassVar[int]
    PER_MEASUREMENT_FIELD_NUMBER: _ClassVar[int]
    position: ErrorStats
    orientation: ErrorStats
    point: ErrorStats
    ball_bar: ErrorStats
    per_measurement: _containers.RepeatedScalarFieldContainer[float]
    def __init__(self, position: _Optional[_Union[ErrorStats, _Mapping]] = ..., orientation: _Optional[_Union[ErrorStats, _Mapping]] = ..., point: _Optional[_Union[ErrorStats, _Mapping]] = ..., ball_bar: _Optional[_Union[ErrorStats, _Mapping]] = ..., per_measurement: _Optional[_Iterable[float]] = ...) -> None: ...

class CalibrationTerm(_message.Message):
    __slots__ = ("name", "coefficient")
    NAME_FIELD_NUMBER: _ClassVar[int]
    COEFFICIENT_FIELD_NUMBER: _ClassVar[int]
    name: str
    coefficient: float
    def __init__(self, name: _Optional[str] = ..., coefficient: _Optional[float] = ...) -> None: ...

class CalibrationCombination(_message.Message):
    __slots__ = ("terms",)
    TERMS_FIELD_NUMBER: _ClassVar[int]
    terms: _containers.RepeatedCompositeFieldContainer[CalibrationTerm]
    def __init__(self, terms: _Optional[_Iterable[_Union[CalibrationTerm, _Mapping]]] = ...) -> None: ...

class CalibrateResponse(_message.Message):
    __slots__ = ("robot", "parameters", "fit_before", "fit_after", "validation_before", "validation_after", "rank", "condition", "iterations", "unidentifiable", "weighted_rms_before", "weighted_rms_after")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    PARAMETERS_FIELD_NUMBER: _ClassVar[int]
    FIT_BEFORE_FIELD_NUMBER: _ClassVar[int]
    FIT_AFTER_FIELD_NUMBER: _ClassVar[int]
    VALIDATION_BEFORE_FIELD_NUMBER: _ClassVar[int]
    VALIDATION_AFTER_FIELD_NUMBER: _ClassVar[int]
    RANK_FIELD_NUMBER: _ClassVar[int]
    CONDITION_FIELD_NUMBER: _ClassVar[int]
    ITERATIONS_FIELD_NUMBER: _ClassVar[int]
    UNIDENTIFIABLE_FIELD_NUMBER: _ClassVar[int]
    WEIGHTED_RMS_BEFORE_FIELD_NUMBER: _ClassVar[int]
    WEIGHTED_RMS_AFTER_FIELD_NUMBER: _ClassVar[int]
    robot: Robot
    parameters: _containers.RepeatedCompositeFieldContainer[CalibrationParameter]
    fit_before: CalibrationErrors
    fit_after: CalibrationErrors
    validation_before: CalibrationErrors
    validation_after: CalibrationErrors
    rank: int
    condition: float
    iterations: int
    unidentifiable: _containers.RepeatedCompositeFieldContainer[CalibrationCombination]
    weighted_rms_before: float
    weighted_rms_after: float
    def __init__(self, robot: _Optional[_Union[Robot, _Mapping]] = ..., parameters: _Optional[_Iterable[_Union[CalibrationParameter, _Mapping]]] = ..., fit_before: _Optional[_Union[CalibrationErrors, _Mapping]] = ..., fit_after: _Optional[_Union[CalibrationErrors, _Mapping]] = ..., validation_before: _Optional[_Union[CalibrationErrors, _Mapping]] = ..., validation_after: _Optional[_Union[CalibrationErrors, _Mapping]] = ..., rank: _Optional[int] = ..., condition: _Optional[float] = ..., iterations: _Optional[int] = ..., unidentifiable: _Optional[_Iterable[_Union[CalibrationCombination, _Mapping]]] = ..., weighted_rms_before: _Optional[float] = ..., weighted_rms_after: _Optional[float] = ...) -> None: ...

class CalibrationPosesRequest(_message.Message):
    __slots__ = ("robot", "count", "kind", "region_min", "region_max", "targets", "ball_bar_base", "ball_bar_platform", "noise", "parameters", "candidates", "seed")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    COUNT_FIELD_NUMBER: _ClassVar[int]
    KIND_FIELD_NUMBER: _ClassVar[int]
    REGION_MIN_FIELD_NUMBER: _ClassVar[int]
    REGION_MAX_FIELD_NUMBER: _ClassVar[int]
    TARGETS_FIELD_NUMBER: _ClassVar[int]
    BALL_BAR_BASE_FIELD_NUMBER: _ClassVar[int]
    BALL_BAR_PLATFORM_FIELD_NUMBER: _ClassVar[int]
    NOISE_FIELD_NUMBER: _ClassVar[int]
    PARAMETERS_FIELD_NUMBER: _ClassVar[int]
    CANDIDATES_FIELD_NUMBER: _ClassVar[int]
    SEED_FIELD_NUMBER: _ClassVar[int]
    robot: RobotRef
    count: int
    kind: CalibrationKind
    region_min: _containers.RepeatedScalarFieldContainer[float]
    region_max: _containers.RepeatedScalarFieldContainer[float]
    targets: _containers.RepeatedScalarFieldContainer[float]
    ball_bar_base: _containers.RepeatedScalarFieldContainer[float]
    ball_bar_platform: _containers.RepeatedScalarFieldContainer[float]
    noise: CalibrationNoise
    parameters: _containers.RepeatedScalarFieldContainer[CalibrationGroup]
    candidates: int
    seed: int
    def __init__(self, robot: _Optional[_Union[RobotRef, _Mapping]] = ..., count: _Optional[int] = ..., kind: _Optional[_Union[CalibrationKind, str]] = ..., region_min: _Optional[_Iterable[float]] = ..., region_max: _Optional[_Iterable[float]] = ..., targets: _Optional[_Iterable[float]] = ..., ball_bar_base: _Optional[_Iterable[float]] = ..., ball_bar_platform: _Optional[_Iterable[float]] = ..., noise: _Optional[_Union[CalibrationNoise, _Mapping]] = ..., parameters: _Optional[_Iterable[_Union[CalibrationGroup, str]]] = ..., candidates: _Optional[int] = ..., seed: _Optional[int] = ...) -> None: ...

class CalibrationPosesResponse(_message.Message):
    __slots__ = ("robot", "kind", "poses", "condition", "rank", "random_condition", "random_rank")
    ROBOT_FIELD_NUMBER: _ClassVar[int]
    KIND_FIELD_NUMBER: _ClassVar[int]
    POSES_FIELD_NUMBER: _ClassVar[int]
    CONDITION_FIELD_NUMBER: _ClassVar[int]
    RANK_FIELD_NUMBER: _ClassVar[int]
    RANDOM_CONDITION_FIELD_NUMBER: _ClassVar[int]
    RANDOM_RANK_FIELD_NUMBER: _ClassVar[int]
    robot: str
    kind: CalibrationKind
    poses: _containers.RepeatedScalarFieldContainer[float]
    condition: float
    rank: int
    random_condition: float
    random_rank: int
    def __init__(self, robot: _Optional[str] = ..., kind: _Optional[_Union[CalibrationKind, str]] = ..., poses: _Optional[_Iterable[float]] = ..., condition: _Optional[float] = ..., rank: _Optional[int] = ..., random_condition: _Optional[float] = ..., random_rank: _Optional[int] = ...) -> None: ...
