//! Monitoring allocates nothing per frame once its buffers have grown: decoding a frame,
//! evaluating the contexts, tracking manoeuvres. Only frames that emit events allocate
//! (the events themselves). Counted with a counting allocator, not timed.
// A global allocator is unsafe to implement; this one only counts and defers to System.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

fn count(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    f();
    ALLOCATIONS.load(Ordering::Relaxed) - before
}

#[test]
fn decoding_evaluating_and_tracking_do_not_allocate_per_frame() {
    let m = tscx_model::load(&tscx_model::SourceFile::new(
        "o.tsc",
        include_str!("../../../examples/overtaking.tsc"),
    ))
    .model
    .unwrap();
    let c = tscx_monitor::compile(&m).unwrap();
    let text = include_str!("../../../tests/fixtures/overtaking-nominal.jsonl");
    let lines: Vec<&str> = text.lines().collect();
    let mut d = tscx_io::Decoder::default();
    let mut f = tscx_monitor::SlotFrame::default();
    // Warm the buffers up on the whole trace, then count.
    for l in &lines {
        d.decode(&c.layout, l, &mut f).unwrap();
    }
    assert_eq!(
        count(|| for l in &lines {
            d.decode(&c.layout, l, &mut f).unwrap()
        }),
        0,
        "decoding allocates"
    );

    let frames: Vec<tscx_monitor::SlotFrame> = lines
        .iter()
        .map(|l| {
            let mut f = tscx_monitor::SlotFrame::default();
            d.decode(&c.layout, l, &mut f).unwrap();
            f
        })
        .collect();
    let mut ev = tscx_monitor::eval::Evaluator::new(&c).expect("the tapes build");
    let mut out = vec![Default::default(); c.contexts.len()];
    ev.contexts(&c, &frames[0], &mut out);
    let n = count(|| {
        for f in &frames {
            ev.begin_frame();
            ev.contexts(&c, f, &mut out);
        }
    });
    assert_eq!(n, 0, "evaluating the contexts allocates");

    let mut mon = tscx_monitor::Monitor::new(&m, Default::default()).unwrap();
    let mut events = Vec::with_capacity(64);
    let mut quiet = 0;
    for f in &frames {
        events.clear();
        let n = count(|| mon.step(f, &mut events));
        if events.is_empty() {
            assert_eq!(n, 0, "a frame without events allocated at t = {}", f.t);
            quiet += 1;
        }
    }
    assert!(quiet > 400, "most frames emit nothing");
}
