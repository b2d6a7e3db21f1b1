//! The CARLA ROS bridge's topics, as the paper's monitors read them: the message
//! definitions (stored in every bag tscx writes, with their dependencies, the way rosbag2
//! stores them) and the messages of one frame of the simulator.

use std::collections::BTreeMap;

use tscx_model::frame::{Frame, Value as FrameValue};

use crate::schema::{set, Schema, Value};

/// The ego vehicle's odometry (nav_msgs/Odometry).
pub const ODOMETRY: &str = "/carla/ego_vehicle/odometry";
/// The other actors (derived_object_msgs/ObjectArray).
pub const OBJECTS: &str = "/carla/ego_vehicle/objects";
/// The ego vehicle's status (carla_msgs/CarlaEgoVehicleStatus).
pub const STATUS: &str = "/carla/ego_vehicle/vehicle_status";
/// Not a bridge topic: the bridge publishes no light state (see docs/ros2.md). tscx
/// writes the ego vehicle's `carla.VehicleLightState` bits here, as a user would.
pub const LIGHTS: &str = "/carla/ego_vehicle/light_state";

/// `carla.VehicleLightState.RightBlinker` and `LeftBlinker`.
pub const RIGHT_BLINKER: u32 = 0x10;
/// See [`RIGHT_BLINKER`].
pub const LEFT_BLINKER: u32 = 0x20;

/// Message definitions by type name: the field lines of each, comments left out.
const DEFINITIONS: &[(&str, &str)] = &[
    ("builtin_interfaces/Time", "int32 sec\nuint32 nanosec"),
    ("std_msgs/Header", "builtin_interfaces/Time stamp\nstring frame_id"),
    ("std_msgs/UInt32", "uint32 data"),
    ("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z"),
    ("geometry_msgs/Point32", "float32 x\nfloat32 y\nfloat32 z"),
    ("geometry_msgs/Quaternion", "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1"),
    ("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z"),
    ("geometry_msgs/Pose", "Point position\nQuaternion orientation"),
    ("geometry_msgs/PoseWithCovariance", "Pose pose\nfloat64[36] covariance"),
    ("geometry_msgs/Twist", "Vector3 linear\nVector3 angular"),
    ("geometry_msgs/TwistWithCovariance", "Twist twist\nfloat64[36] covariance"),
    ("geometry_msgs/Accel", "Vector3 linear\nVector3 angular"),
    ("geometry_msgs/Polygon", "Point32[] points"),
    (
        "shape_msgs/SolidPrimitive",
        "uint8 BOX=1\nuint8 SPHERE=2\nuint8 CYLINDER=3\nuint8 CONE=4\nuint8 PRISM=5\nuint8 type\nfloat64[<=3] dimensions\ngeometry_msgs/Polygon polygon",
    ),
    (
        "nav_msgs/Odometry",
        "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist",
    ),
    (
        "derived_object_msgs/Object",
        "std_msgs/Header header\nuint32 id\nuint8 detection_level\nbool object_classified\ngeometry_msgs/Pose pose\ngeometry_msgs/Twist twist\ngeometry_msgs/Accel accel\ngeometry_msgs/Polygon polygon\nshape_msgs/SolidPrimitive shape\nuint8 classification\nuint8 classification_certainty\nuint32 classification_age\nuint8 OBJECT_DETECTED=0\nuint8 OBJECT_TRACKED=1\nuint8 CLASSIFICATION_UNKNOWN=0\nuint8 CLASSIFICATION_CAR=6",
    ),
    (
        "derived_object_msgs/ObjectArray",
        "std_msgs/Header header\nderived_object_msgs/Object[] objects",
    ),
    (
        "carla_msgs/CarlaEgoVehicleControl",
        "std_msgs/Header header\nfloat32 throttle\nfloat32 steer\nfloat32 brake\nbool hand_brake\nbool reverse\nint32 gear\nbool manual_gear_shift",
    ),
    (
        "carla_msgs/CarlaEgoVehicleStatus",
        "std_msgs/Header header\nfloat32 velocity\ngeometry_msgs/Accel acceleration\ngeometry_msgs/Quaternion orientation\nCarlaEgoVehicleControl control",
    ),
];

fn definition(name: &str) -> Option<&'static str> {
    DEFINITIONS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, d)| *d)
}

/// The types a definition's fields name, fully qualified.
fn field_types(pkg: &str, def: &str) -> Vec<String> {
    def.lines()
        .filter_map(|l| l.split_whitespace().next())
        .filter(|ty| !ty.contains('='))
        .map(|ty| ty.split('[').next().unwrap_or(ty))
        .filter(|ty| ty.chars().next().is_some_and(|c| c.is_ascii_uppercase()) || ty.contains('/'))
        .map(|ty| {
            if ty.contains('/') {
                ty.to_string()
            } else {
                format!("{pkg}/{ty}")
            }
        })
        .collect()
}

/// The `ros2msg` schema text of a type: its definition, then every dependency after a
/// line of 80 `=` and a `MSG: pkg/Type` header, as rosbag2 writes it.
pub fn schema_text(name: &str) -> Option<String> {
    let short = name.replace("/msg/", "/");
    let mut out = definition(&short)?.to_string();
    out.push('\n');
    let mut seen = vec![short.clone()];
    let mut todo = vec![short];
    while let Some(t) = todo.pop() {
        let pkg = t.split('/').next().unwrap_or("");
        for dep in field_types(pkg, definition(&t)?) {
            if !seen.contains(&dep) {
                seen.push(dep.clone());
                let def = definition(&dep)?;
                out.push_str(&"=".repeat(80));
                out.push_str(&format!("\nMSG: {dep}\n{def}\n"));
                todo.push(dep);
            }
        }
    }
    Some(out)
}

/// The schema of a CARLA bridge type, e.g. `nav_msgs/msg/Odometry`.
pub fn schema(name: &str) -> Schema {
    let text = schema_text(name).unwrap_or_default();
    // The definitions above are tscx's own and parse; a failure is a bug caught by tests.
    Schema::parse(name, &text).unwrap_or_else(|e| panic!("built-in schema {name}: {e}"))
}

/// The four topics with their types, in the order they are written each frame.
pub const TOPICS: [(&str, &str); 4] = [
    (ODOMETRY, "nav_msgs/msg/Odometry"),
    (OBJECTS, "derived_object_msgs/msg/ObjectArray"),
    (STATUS, "carla_msgs/msg/CarlaEgoVehicleStatus"),
    (LIGHTS, "std_msgs/msg/UInt32"),
];

fn f64v(x: f64) -> Value {
    Value::F64(x)
}

fn pos(o: &tscx_model::frame::Object) -> (f64, f64) {
    match o.get("pos") {
        Some(FrameValue::Vec2(x, y)) => (x, y),
        _ => (f64::NAN, f64::NAN),
    }
}

fn num(o: &tscx_model::frame::Object, name: &str) -> f64 {
    match o.get(name) {
        Some(FrameValue::Num(x)) => x,
        _ => f64::NAN,
    }
}

fn flag(o: &tscx_model::frame::Object, name: &str) -> bool {
    matches!(o.get(name), Some(FrameValue::Bool(true)))
}

fn stamp(v: &mut Value, t_ns: u64) {
    set(
        v,
        "header.stamp.sec",
        Value::I32((t_ns / 1_000_000_000) as i32),
    );
    set(
        v,
        "header.stamp.nanosec",
        Value::U32((t_ns % 1_000_000_000) as u32),
    );
    set(v, "header.frame_id", Value::String("map".into()));
}

/// Numeric actor ids for the simulator's cars (the object array names actors by number):
/// 1, 2, … in the order the cars first appear.
#[derive(Debug, Clone, Default)]
pub struct ActorIds(BTreeMap<String, u32>);

impl ActorIds {
    /// Number the cars of a frame not seen before.
    pub fn observe(&mut self, f: &Frame) {
        for o in &f.objects {
            if o.id != f.ego && o.class == "Car" && !self.0.contains_key(&o.id) {
                let k = self.0.len() as u32 + 1;
                self.0.insert(o.id.clone(), k);
            }
        }
    }

    /// A car's id; 0 for one never observed.
    pub fn id(&self, name: &str) -> u32 {
        self.0.get(name).copied().unwrap_or(0)
    }

    /// id → name, for `[arrays.vehicles.names]` and the `tscx.names` record.
    pub fn names(&self) -> BTreeMap<String, String> {
        self.0
            .iter()
            .map(|(name, id)| (id.to_string(), name.clone()))
            .collect()
    }
}

/// The bridge's messages for one frame: ego's odometry, status and light state, and the
/// other cars as an object array (element ids from `ids`, one per non-ego car).
pub struct FrameMessages {
    /// On [`ODOMETRY`].
    pub odometry: Value,
    /// On [`OBJECTS`].
    pub objects: Value,
    /// On [`STATUS`].
    pub status: Value,
    /// On [`LIGHTS`].
    pub lights: Value,
}

/// Messages for a frame of the simulator; `ids` gives each non-ego car its numeric id.
pub fn messages(
    schemas: &[Schema; 4],
    frame: &Frame,
    t_ns: u64,
    ids: &dyn Fn(&str) -> u32,
) -> FrameMessages {
    let [odo_s, arr_s, status_s, lights_s] = schemas;
    let ego = frame.object(&frame.ego).map(|i| &frame.objects[i]);
    let mut odometry = odo_s.zero();
    stamp(&mut odometry, t_ns);
    set(
        &mut odometry,
        "child_frame_id",
        Value::String("ego_vehicle".into()),
    );
    let mut status = status_s.zero();
    stamp(&mut status, t_ns);
    let mut lights = lights_s.zero();
    if let Some(e) = ego {
        let (x, y) = pos(e);
        set(&mut odometry, "pose.pose.position.x", f64v(x));
        set(&mut odometry, "pose.pose.position.y", f64v(y));
        set(&mut odometry, "pose.pose.orientation.w", f64v(1.0));
        // Odometry's twist is in the vehicle's frame: forward speed is linear.x.
        set(&mut odometry, "twist.twist.linear.x", f64v(num(e, "v")));
        set(&mut status, "velocity", Value::F32(num(e, "v") as f32));
        set(&mut status, "orientation.w", f64v(1.0));
        let bits = if flag(e, "indicators_left") {
            LEFT_BLINKER
        } else {
            0
        } | if flag(e, "indicators_right") {
            RIGHT_BLINKER
        } else {
            0
        };
        set(&mut lights, "data", Value::U32(bits));
    }
    let mut objects = arr_s.zero();
    stamp(&mut objects, t_ns);
    let element = arr_s
        .element_schema("derived_object_msgs/Object")
        .map(|s| s.zero())
        .unwrap_or(Value::Message(Default::default()));
    let mut items = Vec::new();
    for o in &frame.objects {
        if o.id == frame.ego || o.class != "Car" {
            continue;
        }
        let mut m = element.clone();
        stamp(&mut m, t_ns);
        let (x, y) = pos(o);
        set(&mut m, "id", Value::U32(ids(&o.id)));
        set(&mut m, "detection_level", Value::U8(1));
        set(&mut m, "object_classified", Value::Bool(true));
        set(&mut m, "pose.position.x", f64v(x));
        set(&mut m, "pose.position.y", f64v(y));
        set(&mut m, "pose.orientation.w", f64v(1.0));
        set(&mut m, "twist.linear.x", f64v(num(o, "v")));
        set(&mut m, "shape.type", Value::U8(1));
        set(
            &mut m,
            "shape.dimensions",
            Value::PrimitiveSeq(
                re_ros_msg::deserialize::primitive_array::PrimitiveArray::F64(vec![4.5, 1.8, 1.5]),
            ),
        );
        set(&mut m, "classification", Value::U8(6));
        set(&mut m, "classification_certainty", Value::U8(255));
        items.push(m);
    }
    set(&mut objects, "objects", Value::Sequence(items));
    FrameMessages {
        odometry,
        objects,
        status,
        lights,
    }
}
