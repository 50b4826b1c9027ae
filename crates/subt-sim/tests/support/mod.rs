//! Test support of subt-sim's tests (each no-allocation test file has `mod support;`): the
//! workspace's one counting global allocator, `crates/subt-core/tests/support/counting_alloc.rs`,
//! which counts only the allocations of the thread inside [`counting_alloc::counted`].

#[path = "../../../subt-core/tests/support/counting_alloc.rs"]
pub mod counting_alloc;
