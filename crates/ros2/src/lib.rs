//! ROS 2 data for the monitor, with no ROS installation: rosbag2 MCAP bags read in
//! bounded memory (a bare `.mcap` or a rosbag2 directory), CDR messages decoded through
//! the `ros2msg` schemas the bag stores, topics and fields mapped onto the spec's object
//! model (`mapping`) and read through decoding plans compiled from the mapping's field
//! paths (`plan`), and frames assembled at a fixed rate or on a trigger topic
//! (`assemble`). It also writes bags of the CARLA bridge's topics (`carla`), so that the
//! simulator's runs are sample bags.

pub mod assemble;
pub mod bag;
pub mod carla;
#[cfg(feature = "live")]
pub mod live;
pub mod mapping;
pub mod plan;
pub mod schema;
pub mod serde_cdr;

use std::path::Path;

pub use assemble::{Assembler, BagSource, Item, SourceError};
pub use bag::{BagError, BagReader, BagWriter};
pub use mapping::{Clock, RosMapping};

/// Whether a path names a bag: a `.mcap` file or a rosbag2 directory.
pub fn is_bag(path: &str) -> bool {
    let p = Path::new(path);
    path.ends_with(".mcap") || (p.is_dir() && p.join("metadata.yaml").is_file())
}

/// Write frames (of the simulator) as a bag of the CARLA bridge's topics. Non-ego cars
/// become elements of the object array with ids 1, 2, … in the order they first appear
/// (`carla::ActorIds`); the `tscx.names` metadata record keeps the names of the cars of
/// the first frame. Returns the number of frames.
pub fn write_carla_bag(
    path: &Path,
    frames: impl IntoIterator<Item = tscx_model::frame::Frame>,
) -> Result<u64, BagError> {
    let err = |m: String| BagError {
        file: path.display().to_string(),
        message: m,
    };
    let mut w = BagWriter::create(path)?;
    let schemas = carla::TOPICS.map(|(_, ty)| carla::schema(ty));
    for (topic, ty) in carla::TOPICS {
        let text = carla::schema_text(ty).ok_or_else(|| err(format!("no schema for {ty}")))?;
        w.topic(topic, ty, &text)?;
    }
    let mut ids = carla::ActorIds::default();
    let mut n = 0u64;
    let mut frames = frames.into_iter().peekable();
    // The names go first, so that a reader knows them before the first array.
    if let Some(first) = frames.peek() {
        ids.observe(first);
        w.names(&ids.names())?;
    }
    for f in frames {
        ids.observe(&f);
        let t_ns = (f.t * 1e9).round().max(0.0) as u64;
        let m = carla::messages(&schemas, &f, t_ns, &|name| ids.id(name));
        for (topic, v) in [
            (carla::ODOMETRY, &m.odometry),
            (carla::OBJECTS, &m.objects),
            (carla::STATUS, &m.status),
            (carla::LIGHTS, &m.lights),
        ] {
            w.write(topic, t_ns, v)?;
        }
        n += 1;
    }
    w.finish()?;
    Ok(n)
}
