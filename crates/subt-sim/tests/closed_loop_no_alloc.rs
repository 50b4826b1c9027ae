//! After set-up, a control step of the closed loop (plant sub-steps, sensors, EKF, navigator
//! with the `sqp` backend, mission, log row into the preallocated log) allocates nothing.

use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use subt_core::Settings;
use subt_sim::runner::{ClosedLoop, Scenario};

struct Counting;

static COUNTING: AtomicBool = AtomicBool::new(false);
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn a_control_step_does_not_allocate() {
    let text = r#"
[world.tunnel]
cross_section = { shape = "rectangular", width_m = 6.0, height_m = 4.0 }
segments = [{ kind = "straight", length_m = 30.0 }]
flight_height_m = 1.0
[start]
position = [2.0, 0.0, 0.0]
[run]
duration = 20.0
[controller.solver]
backend = "sqp"
"#;
    let s = Scenario::from_toml_str(text, "t", "t.toml", Path::new("."), &Settings::default()).unwrap();
    let mut closed_loop = ClosedLoop::new(&s).unwrap();
    // warm up: take-off and the first second of cruise
    for _ in 0..120 {
        assert!(closed_loop.step());
    }
    COUNTING.store(true, Ordering::SeqCst);
    for _ in 0..100 {
        assert!(closed_loop.step());
    }
    COUNTING.store(false, Ordering::SeqCst);
    let n = ALLOCATIONS.load(Ordering::SeqCst);
    assert_eq!(n, 0, "{n} allocations in 100 control steps");
}
