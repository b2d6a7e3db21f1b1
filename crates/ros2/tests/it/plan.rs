//! Decoding plans against the value-tree decoder: on messages of every kind of field,
//! valid and then mutated (bytes flipped, counts and lengths overwritten, truncated,
//! extended, another encapsulation), a plan accepts exactly what the tree decoder
//! accepts and reads exactly the values the tree has at its paths.

use proptest::prelude::*;
use tscx_ros2::carla;
use tscx_ros2::plan::{Fields, Needs, Plan};
use tscx_ros2::schema::{get, set, Leaf, PrimitiveArray, Schema, Value};

/// Every kind of field a ROS 2 message has: each width of number, booleans, strings,
/// fixed arrays and sequences of each (of messages too, short and long, of fixed and of
/// variable size), an enumeration, nesting.
const MIXED: &str = "\
std_msgs/Header header
bool flag
int8 a
uint8 b
char c
byte d
int16 e
uint16 f
int32 g
uint32 h
int64 i
uint64 j
float32 k
float64 l
string name
string<=8 short
bool[3] flags
float32[2] pair
string[2] words
int16[] shorts
bool[] switches
string[] tags
test_msgs/Point3[] points
int32 between
test_msgs/Point3[12] many
test_msgs/Point3[2] two
test_msgs/Kind kind
test_msgs/Kind[] kinds
test_msgs/Item[] items
test_msgs/Item[2] pair_items
uint8 tail
float64 last
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
================================================================================
MSG: test_msgs/Point3
float64 x
float64 y
float64 z
================================================================================
MSG: test_msgs/Kind
uint8 CAR=0
uint8 TRUCK=1
================================================================================
MSG: test_msgs/Item
uint32 id
string label
bool visible
test_msgs/Point3 position
float32[] weights
test_msgs/Inner[] inner
int8 last
================================================================================
MSG: test_msgs/Inner
uint8 tag
float64 value
";

/// Few bytes, most of them booleans: a mutation mostly hits one, which must then be
/// refused unless it stays 0 or 1.
const FLAGS: &str = "\
bool single
bool[] switches
uint8 between
bool[2] pair
string label
bool[] more
";

fn schemas() -> Vec<Schema> {
    let mut out: Vec<Schema> = carla::TOPICS
        .iter()
        .map(|(_, ty)| carla::schema(ty))
        .collect();
    out.push(Schema::parse("test_msgs/msg/Mixed", MIXED).expect("the mixed schema parses"));
    out.push(Schema::parse("test_msgs/msg/Flags", FLAGS).expect("the flags schema parses"));
    out
}

/// A small deterministic generator, seeded by proptest.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        // xorshift64*
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: u64) -> u64 {
        self.next() % n.max(1)
    }
}

/// A message of the schema with sequences of 0 to 3 elements and random scalars.
fn message(schema: &Schema, rng: &mut Rng) -> Value {
    let mut v = schema.zero();
    fill(schema, &mut v, "", rng);
    v
}

fn fill(schema: &Schema, v: &mut Value, path: &str, rng: &mut Rng) {
    let sequence = matches!(v, Value::Sequence(_));
    match v {
        Value::Message(fields) => {
            for (name, f) in fields.iter_mut() {
                let p = if path.is_empty() {
                    name.clone()
                } else {
                    format!("{path}.{name}")
                };
                fill(schema, f, &p, rng);
            }
        }
        Value::Sequence(xs) | Value::Array(xs) => {
            let elem = match schema.leaf(path) {
                Ok(Leaf::Array(ty)) => schema.element_schema(&ty),
                _ => None,
            };
            // An enumeration's element type has constants only, and is one octet.
            let enumeration = elem
                .as_ref()
                .is_some_and(|es| matches!(es.zero(), Value::Message(f) if f.is_empty()));
            if let (true, true) = (sequence, enumeration) {
                *xs = (0..rng.below(4))
                    .map(|_| Value::U8(rng.next() as u8))
                    .collect();
            } else if let (true, Some(es)) = (sequence, &elem) {
                *xs = (0..rng.below(4)).map(|_| message(es, rng)).collect();
            } else {
                for x in xs.iter_mut() {
                    match &elem {
                        Some(es) if matches!(x, Value::Message(_)) => *x = message(es, rng),
                        _ => fill(schema, x, "", rng),
                    }
                }
            }
        }
        Value::PrimitiveArray(a) => {
            let n = tscx_ros2::serde_cdr::prim_values(a).len();
            let like = tscx_ros2::serde_cdr::prim_values(a)
                .first()
                .cloned()
                .unwrap_or(Value::U8(0));
            *v = Value::Array((0..n).map(|_| random_scalar(&like, rng)).collect());
        }
        Value::PrimitiveSeq(a) => {
            let like = sample(a);
            // At most 3: bounded sequences (`float64[<=3]`) hold no more.
            *v = Value::Sequence(
                (0..rng.below(4))
                    .map(|_| random_scalar(&like, rng))
                    .collect(),
            );
        }
        scalar => *scalar = random_scalar(scalar, rng),
    }
}

/// A value of an (empty) primitive sequence's element type.
fn sample(a: &PrimitiveArray) -> Value {
    match a {
        PrimitiveArray::Bool(_) => Value::Bool(false),
        PrimitiveArray::I8(_) => Value::I8(0),
        PrimitiveArray::U8(_) => Value::U8(0),
        PrimitiveArray::I16(_) => Value::I16(0),
        PrimitiveArray::U16(_) => Value::U16(0),
        PrimitiveArray::I32(_) => Value::I32(0),
        PrimitiveArray::U32(_) => Value::U32(0),
        PrimitiveArray::I64(_) => Value::I64(0),
        PrimitiveArray::U64(_) => Value::U64(0),
        PrimitiveArray::F32(_) => Value::F32(0.0),
        PrimitiveArray::F64(_) => Value::F64(0.0),
        PrimitiveArray::String(_) => Value::String(String::new()),
    }
}

fn random_scalar(like: &Value, rng: &mut Rng) -> Value {
    let r = rng.next();
    match like {
        Value::Bool(_) => Value::Bool(r & 1 == 1),
        Value::I8(_) => Value::I8(r as i8),
        Value::U8(_) => Value::U8(r as u8),
        Value::I16(_) => Value::I16(r as i16),
        Value::U16(_) => Value::U16(r as u16),
        Value::I32(_) => Value::I32(r as i32),
        Value::U32(_) => Value::U32(r as u32),
        Value::I64(_) => Value::I64(r as i64),
        Value::U64(_) => Value::U64(r),
        Value::F32(_) => Value::F32(f32::from_bits(r as u32)),
        Value::F64(_) => Value::F64(f64::from_bits(r)),
        Value::String(_) => {
            let words = ["", "car", "the van", "Lkw", "ä", "x\0", "truck-7"];
            Value::String(words[(r % words.len() as u64) as usize].to_string())
        }
        other => other.clone(),
    }
}

/// Every scalar path from the root, every array of messages with the scalar paths of
/// its elements, and paths that lead nowhere or to messages and arrays.
fn paths(schema: &Schema, v: &Value) -> (Vec<String>, Vec<(String, Vec<String>)>) {
    let mut scalars = Vec::new();
    let mut arrays = Vec::new();
    walk(schema, v, "", &mut scalars, &mut arrays);
    scalars.extend(["no.such.field", "header", "header.stamp", "points", "x"].map(String::from));
    (scalars, arrays)
}

fn walk(
    schema: &Schema,
    v: &Value,
    path: &str,
    scalars: &mut Vec<String>,
    arrays: &mut Vec<(String, Vec<String>)>,
) {
    match v {
        Value::Message(fields) => {
            for (name, f) in fields {
                let p = if path.is_empty() {
                    name.clone()
                } else {
                    format!("{path}.{name}")
                };
                walk(schema, f, &p, scalars, arrays);
            }
        }
        Value::Sequence(_)
        | Value::Array(_)
        | Value::PrimitiveArray(_)
        | Value::PrimitiveSeq(_) => {
            let mut inner = vec!["nowhere".to_string()];
            if let Ok(Leaf::Array(ty)) = schema.leaf(path) {
                if let Some(es) = schema.element_schema(&ty) {
                    let mut nested = Vec::new();
                    walk(&es, &es.zero(), "", &mut inner, &mut nested);
                }
            }
            arrays.push((path.to_string(), inner));
        }
        _ => scalars.push(path.to_string()),
    }
}

/// Needs of a random choice of those paths.
fn needs(schema: &Schema, v: &Value, rng: &mut Rng) -> Needs {
    let (scalars, arrays) = paths(schema, v);
    let mut n = Needs::new();
    for p in scalars.iter().filter(|_| rng.below(3) == 0) {
        n.top_slot(p);
    }
    for (a, inner) in &arrays {
        if rng.below(2) == 0 {
            continue;
        }
        for p in inner {
            if rng.below(2) == 0 {
                n.cell_slot(a, p);
            }
        }
        n.cell_slot(a, &inner[0]);
    }
    n
}

fn mutate(payload: &mut Vec<u8>, rng: &mut Rng) {
    match rng.below(7) {
        0 => {}
        1 => {
            for _ in 0..1 + rng.below(4) {
                let i = rng.below(payload.len() as u64) as usize;
                payload[i] = rng.next() as u8;
            }
        }
        2 => {
            // A count or a length: 4 aligned bytes after the encapsulation.
            let words = (payload.len().saturating_sub(4)) / 4;
            if words > 0 {
                let at = 4 + 4 * rng.below(words as u64) as usize;
                let x: u32 = match rng.below(4) {
                    0 => rng.below(5) as u32,
                    1 => rng.below(70) as u32,
                    2 => 100_000_001,
                    _ => rng.next() as u32,
                };
                payload[at..at + 4].copy_from_slice(&x.to_le_bytes());
            }
        }
        3 => payload.truncate(rng.below(payload.len() as u64 + 1) as usize),
        4 => payload.extend((0..1 + rng.below(9)).map(|_| rng.next() as u8)),
        5 => payload[1] = 0x00, // the same bytes read as big-endian
        _ => payload[1] = rng.below(4) as u8,
    }
}

/// Floats compared by what they print, so that equal NaNs are equal.
fn same(a: &Fields, b: &Fields) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

fn check(seed: u64) -> Result<(), TestCaseError> {
    let mut rng = Rng(seed | 1);
    for schema in schemas() {
        let v = message(&schema, &mut rng);
        let needs = needs(&schema, &v, &mut rng);
        let plan = Plan::compile(&schema, &needs).expect("every field kind is planned");
        let mut payload = schema.encode(&v).expect("a message of the schema encodes");
        mutate(&mut payload, &mut rng);
        let tree = schema.decode(&payload);
        let planned = plan.decode(&payload);
        match (&tree, &planned) {
            (Ok(t), Ok(p)) => {
                let want = Fields::from_value(&needs, t);
                prop_assert!(
                    same(p, &want),
                    "{}: the plan read\n{p:?}\nthe tree has\n{want:?}\nneeds {needs:?}",
                    schema.name
                );
            }
            (Err(_), Err(_)) => {}
            _ => prop_assert!(
                false,
                "{}: the tree decoder says {:?}, the plan {:?} ({} bytes; needs {needs:?})",
                schema.name,
                tree.as_ref().map(|_| "ok"),
                planned.as_ref().map(|_| "ok"),
                payload.len()
            ),
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn plans_decode_as_the_tree_decoder_does(seed in any::<u64>()) {
        check(seed)?;
    }
}

#[test]
fn unmutated_messages_read_their_values() {
    // Without mutation every message decodes, and the plan reads the values that were
    // written (not merely the same as the tree: the values put in).
    let schema = Schema::parse("test_msgs/msg/Mixed", MIXED).expect("parses");
    let mut v = schema.zero();
    set(&mut v, "header.stamp.sec", Value::I32(7));
    set(&mut v, "l", Value::F64(-2.5));
    set(&mut v, "name", Value::String("the van".into()));
    set(&mut v, "kind", Value::U8(1));
    let es = schema.element_schema("test_msgs/Item").expect("item type");
    let mut item = es.zero();
    set(&mut item, "id", Value::U32(42));
    set(&mut item, "position.y", Value::F64(3.5));
    set(&mut item, "label", Value::String("truck".into()));
    set(&mut v, "items", Value::Sequence(vec![item.clone(), item]));
    let mut n = Needs::new();
    let l = n.top_slot("l");
    let name = n.top_slot("name");
    let kind = n.top_slot("kind");
    let (g, id) = n.cell_slot("items", "id");
    let (_, y) = n.cell_slot("items", "position.y");
    let (_, label) = n.cell_slot("items", "label");
    let plan = Plan::compile(&schema, &n).expect("planned");
    let f = plan
        .decode(&schema.encode(&v).expect("encodes"))
        .expect("decodes");
    use tscx_ros2::plan::Cell;
    assert_eq!(f.top[0], Cell::Num(7.0));
    assert_eq!(f.top[l], Cell::Num(-2.5));
    assert_eq!(f.top[name], Cell::Text("the van".into()));
    assert_eq!(f.top[kind], Cell::Num(1.0));
    let rows: Vec<&[Cell]> = f.rows[g].elements().collect();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[1][id], Cell::Num(42.0));
    assert_eq!(rows[1][y], Cell::Num(3.5));
    assert_eq!(rows[0][label], Cell::Text("truck".into()));
    assert!(get(&v, "items").is_some());
}
