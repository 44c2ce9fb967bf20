//! Entity paths of the recording: one name per thing drawn, shared by the
//! static scene, the per-sample columns and the layout.

/// NED world frame (`ViewCoordinates` FRD: x north, y east, z down).
pub const WORLD: &str = "world";
/// The ground plane z = 0.
pub const GROUND: &str = "world/ground";
/// The take-off point (the NED origin of the initial position, on the ground).
pub const TAKEOFF: &str = "world/takeoff";
/// Waypoints and setpoint steps of the mission phases.
pub const WAYPOINTS: &str = "world/mission/waypoints";
/// Acceptance radii of the waypoints (horizontal rings).
pub const ACCEPTANCE: &str = "world/mission/acceptance";
/// The planned path through the waypoints.
pub const PLANNED_PATH: &str = "world/mission/planned_path";
/// The current position reference (`Sample.refs.p_ned`).
pub const SETPOINT: &str = "world/setpoint";
/// The flown trajectory: `world/trajectory/<mode>/<segment>`.
pub const TRAJECTORY: &str = "world/trajectory";
/// A vertical line from the aircraft down to the ground (updated with the trajectory).
pub const ALTITUDE_LINE: &str = "world/altitude_line";
/// The aircraft: body frame (FRD, origin at the CG) in NED.
pub const AIRCRAFT: &str = "world/aircraft";
/// The airframe mesh.
pub const MODEL: &str = "world/aircraft/model";
/// Invisible points around the CG that the 3D view's eye tracks.
pub const CAMERA_TARGET: &str = "world/aircraft/camera_target";
/// Injected faults active: a red box around the airframe, labelled.
pub const FAULT: &str = "world/aircraft/fault";
/// Body axes (hidden in the default layout; toggle them in the blueprint panel).
pub const BODY_AXES: &str = "world/aircraft/body_axes";
/// Rotor hubs (static translation in body axes).
pub const HUB_R: &str = "world/aircraft/rotor_r";
pub const HUB_L: &str = "world/aircraft/rotor_l";
/// Rotor frames: body axes rotated about y_B by the tilt λ, at the hubs;
/// children: `model`, `disc`, `disc_rim`, `thrust` (arrow, N).
pub const ROTOR_R: &str = "world/aircraft/rotor_r/frame";
pub const ROTOR_L: &str = "world/aircraft/rotor_l/frame";
/// The air's velocity at the aircraft (arrow from the CG, NED, the
/// direction the air moves to; `WIND_M_PER_M_S`).
pub const WIND: &str = "world/wind";
/// Flight-mode and phase lanes.
pub const MODE: &str = "modes/flight_mode";
pub const PHASE: &str = "modes/phase";
/// Event log.
pub const EVENTS: &str = "events";
/// Mission description (static) and the final report.
pub const MISSION: &str = "mission";
pub const REPORT: &str = "report";
