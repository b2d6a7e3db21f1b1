//! Live ROS 2 (`--ros2`): the monitor on topics, the simulator as a publisher of the CARLA
//! bridge's topics. Built with `--features ros2`; without it the flag explains how.

#[cfg(feature = "ros2")]
use crate::args::Common;
use crate::args::Error;

#[cfg(feature = "ros2")]
pub use tscx_ros2::live::LiveOptions;

/// The live ROS 2 settings of the command line.
#[cfg(feature = "ros2")]
pub fn settings(c: &Common) -> Result<tscx_source::LiveSettings, Error> {
    options(c)
}

/// Without live ROS 2 support, `--ros2` still opens a source, which says how to get it.
#[cfg(not(feature = "ros2"))]
pub fn settings(_: &crate::args::Common) -> Result<tscx_source::LiveSettings, Error> {
    Ok(tscx_source::LiveSettings)
}

#[cfg(not(feature = "ros2"))]
pub fn unavailable() -> Error {
    "this tscx was built without live ROS 2 support; build it with `cargo build --release --features ros2` (recorded bags need no feature: --input drive.mcap)".to_string().into()
}

#[cfg(feature = "ros2")]
pub fn options(c: &Common) -> Result<LiveOptions, Error> {
    let localhost_only = match c.discovery.as_deref() {
        None | Some("localhost") => true,
        Some("network") | Some("subnet") => false,
        Some(other) => {
            return Err(
                format!("--discovery {other}: use localhost (the default) or network").into(),
            )
        }
    };
    Ok(LiveOptions {
        domain: c.domain.unwrap_or(0),
        localhost_only,
        idle: c.idle.map(std::time::Duration::from_secs_f64),
        ..LiveOptions::default()
    })
}

/// `tscx simulate --ros2`: publish the run at real time × `--speed`, once every topic has
/// a subscriber (at most `--wait` seconds, default 10).
#[cfg(feature = "ros2")]
pub fn simulate(c: &Common, s: tscx_sim::Scenario) -> Result<u8, Error> {
    let speed = c.speed.unwrap_or(1.0);
    if !(speed > 0.0 && speed.is_finite()) {
        return Err(format!("--speed {speed} must be a positive number").into());
    }
    let mut p = tscx_ros2::live::CarlaPublisher::new(&options(c)?)?;
    let mut sim = tscx_sim::Simulation::new(s, c.seed);
    let name = sim.scenario().name.clone();
    let frames: Vec<_> = std::iter::from_fn(|| sim.next_frame()).collect();
    if let Some(first) = frames.first() {
        let names = tscx_ros2::live::carla_names(first);
        let list: Vec<String> = names
            .iter()
            .map(|(k, v)| format!("{k} = \"{v}\""))
            .collect();
        eprintln!(
            "actor ids, for [arrays.vehicles.names]: {}",
            list.join(", ")
        );
    }
    let wait = c.wait.unwrap_or(10.0);
    let trigger = tscx_ros2::carla::ODOMETRY;
    if !p
        .publisher
        .wait_for_subscriber(trigger, std::time::Duration::from_secs_f64(wait))?
    {
        eprintln!("no subscriber on {trigger} after {wait} s; publishing anyway");
    }
    let started = std::time::Instant::now();
    let t0 = frames.first().map_or(0.0, |f| f.t);
    for f in &frames {
        let due = std::time::Duration::from_secs_f64(((f.t - t0) / speed).max(0.0));
        if let Some(rest) = due.checked_sub(started.elapsed()) {
            std::thread::sleep(rest);
        }
        p.publish(f)?;
    }
    // Reliable delivery finishes before the participant goes away.
    std::thread::sleep(std::time::Duration::from_millis(500));
    eprintln!(
        "published {} frames of scenario `{name}` on the CARLA bridge's topics",
        frames.len()
    );
    Ok(crate::args::EXIT_OK)
}
