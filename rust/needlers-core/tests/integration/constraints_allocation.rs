//! Steady-state solves must not allocate: a counting allocator watches this thread.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use nalgebra::DMatrix;
use needlers_core::constraints::{ConstraintSolver, Law, SolverSettings};

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(|a| a.get())
}

#[test]
fn repeated_solves_do_not_allocate() {
    // Tip block, shaft blocks, one contact and one Coulomb block; diagonally dominant coupling.
    let laws = [
        Law::AxialThreshold { limit: 0.15 },
        Law::AxialThreshold { limit: 0.005 },
        Law::AxialThreshold { limit: 0.005 },
        Law::Unilateral,
        Law::CoulombFriction { mu: 0.3 },
    ];
    let m = 13;
    let w = DMatrix::from_fn(m, m, |i, j| {
        if i == j {
            0.1
        } else {
            0.01 / (1.0 + (i + j) as f64)
        }
    });
    let delta_free: Vec<f64> = (0..m).map(|i| ((i as f64) * 0.7).sin() * 1e-3).collect();
    let bilateral = vec![Law::Bilateral; m];
    let mut lambda = vec![0.0; m];
    let mut solver = ConstraintSolver::new(SolverSettings::default()).unwrap();
    // First calls size the buffers (both paths).
    solver.solve(&w, &delta_free, &laws, &mut lambda).unwrap();
    solver
        .solve(&w, &delta_free, &bilateral, &mut lambda)
        .unwrap();

    let before = allocations();
    assert!(
        before > 0,
        "the counter sees the first solves size their buffers"
    );
    for _ in 0..3 {
        lambda.fill(0.0);
        let r = solver.solve(&w, &delta_free, &laws, &mut lambda).unwrap();
        assert!(r.converged);
        let r = solver
            .solve(&w, &delta_free, &bilateral, &mut lambda)
            .unwrap();
        assert!(r.converged);
    }
    assert_eq!(allocations() - before, 0, "steady-state solves allocated");
}
