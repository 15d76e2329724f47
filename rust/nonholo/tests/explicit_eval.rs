//! The core's explicit-law evaluator (spec `mpc-apf.md` §10.5, §11): point location and its tie
//! rule, the box check, fallbacks, the binary decoder under truncation and corruption, the
//! scheduling grid, and evaluation without allocation. The laws here are small synthetic ones
//! written with `format::encode`; the builder's 66-region law is checked against this reader in
//! `nonholo-mpc/tests/explicit_mpc.rs`.

use nonholo::explicit::format::{encode, fnv1a64, EncodeHeader, EncodeRegion, ExplicitLawBuf, HEADER_LEN};
use nonholo::explicit::{
    DecodeError, ExplicitLaw, Fallback, OperatingPoint, PiecewiseAffineLaw, ScheduledLaw, SchedulingGrid,
};
use nonholo::math::SplitMix64;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// Counts the allocations of each thread (tests run in parallel threads).
struct Counting;

thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The continuous PWA law `u₀ = sat(x₀) = clamp(x₀, −½, ½)`, `u₁ = 2x₁ + x₂ + c` on the box
/// `[−1, 1]³`, as three slabs in x₀ (region order 0: x₀ ≤ −½, 1: middle, 2: x₀ ≥ ½);
/// `with_hole` drops the middle slab.
fn slab_law(v_r: f64, omega_r: f64, c: f64, with_hole: bool) -> Vec<u8> {
    let header = EncodeHeader {
        v_r,
        omega_r,
        period: 0.02,
        horizon: 10,
        zoh: false,
        problem_hash: [7u8; 32],
        box_lo: [-1.0; 3],
        box_hi: [1.0; 3],
    };
    let left_h = [[1.0, 0.0, 0.0]];
    let left_k = [-0.5];
    let mid_h = [[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
    let mid_k = [0.5, 0.5];
    let right_h = [[-1.0, 0.0, 0.0]];
    let right_k = [-0.5];
    let f_sat = [[0.0, 0.0, 0.0], [0.0, 2.0, 1.0]];
    let f_lin = [[1.0, 0.0, 0.0], [0.0, 2.0, 1.0]];
    let (g_left, g_mid, g_right) = ([-0.5, c], [0.0, c], [0.5, c]);
    // Bounding boxes of the regions relaxed by 2e-9 (as the builder writes them).
    let s = 2e-9 + 1e-12;
    let mut regions = vec![
        EncodeRegion {
            h: &left_h,
            k: &left_k,
            f: &f_sat,
            g: &g_left,
            bbox_lo: [-1.0 - s; 3],
            bbox_hi: [-0.5 + s, 1.0 + s, 1.0 + s],
            neighbours: &[1],
        },
        EncodeRegion {
            h: &mid_h,
            k: &mid_k,
            f: &f_lin,
            g: &g_mid,
            bbox_lo: [-0.5 - s, -1.0 - s, -1.0 - s],
            bbox_hi: [0.5 + s, 1.0 + s, 1.0 + s],
            neighbours: &[0, 2],
        },
        EncodeRegion {
            h: &right_h,
            k: &right_k,
            f: &f_sat,
            g: &g_right,
            bbox_lo: [0.5 - s, -1.0 - s, -1.0 - s],
            bbox_hi: [1.0 + s; 3],
            neighbours: &[1],
        },
    ];
    if with_hole {
        regions.remove(1);
        regions[0].neighbours = &[];
        regions[1].neighbours = &[];
    }
    encode(&header, &regions)
}

fn closed_form(x: &[f64; 3], c: f64) -> [f64; 2] {
    [x[0].clamp(-0.5, 0.5), 2.0 * x[1] + x[2] + c]
}

#[test]
fn point_location_reproduces_the_closed_form_law() {
    let bytes = slab_law(0.45, -0.3, 0.1, false);
    let law = ExplicitLaw::<3, 2>::from_bytes(&bytes).unwrap();
    assert_eq!((law.n_regions(), law.n_rows(), law.horizon()), (3, 4, 10));
    assert_eq!(law.operating_point(), (0.45, -0.3));
    assert_eq!(law.problem_hash(), [7u8; 32]);
    let mut rng = SplitMix64::new(1);
    let mut last = None;
    for _ in 0..10_000 {
        let x = [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)];
        let e = law.evaluate(&x).unwrap();
        let want = closed_form(&x, 0.1);
        assert!((e.u[0] - want[0]).abs() < 1e-15 && (e.u[1] - want[1]).abs() < 1e-15);
        let expect_region = if x[0] <= -0.5 {
            0
        } else if x[0] <= 0.5 {
            1
        } else {
            2
        };
        assert_eq!(e.region, expect_region);
        // The warm-start order finds the same region off the facets.
        let w = law.evaluate_from(&x, last).unwrap();
        assert_eq!(w, e);
        last = Some(w.region);
    }
}

#[test]
fn ties_on_a_shared_facet_go_to_the_first_match_and_agree_by_continuity() {
    let bytes = slab_law(0.45, -0.3, 0.0, false);
    let law = ExplicitLaw::<3, 2>::from_bytes(&bytes).unwrap();
    // x₀ = −0.5 (and within the 1e-9 tolerance) belongs to regions 0 and 1: table order → 0.
    for d in [0.0, 5e-10, -5e-10] {
        let x = [-0.5 + d, 0.2, -0.3];
        assert_eq!(law.evaluate(&x).unwrap().region, 0, "d = {d}");
        // Starting from region 1 (the last one), the hint wins; the input agrees to 1e-9.
        let w = law.evaluate_from(&x, Some(1)).unwrap();
        assert_eq!(w.region, 1);
        assert!((w.u[0] - law.evaluate(&x).unwrap().u[0]).abs() <= 1e-9);
    }
    // Beyond the tolerance the point leaves region 0 (in storage order region 1 is next).
    assert_eq!(law.evaluate(&[-0.5 + 2e-9, 0.0, 0.0]).unwrap().region, 1);
    // An out-of-range hint is ignored.
    assert_eq!(law.evaluate_from(&[0.9, 0.0, 0.0], Some(99)).unwrap().region, 2);
}

#[test]
fn outside_the_box_or_in_a_hole_asks_for_the_fallback() {
    let bytes = slab_law(0.45, -0.3, 0.0, false);
    let law = ExplicitLaw::<3, 2>::from_bytes(&bytes).unwrap();
    assert!(law.evaluate(&[1.0 + 0.5e-12, 0.0, 0.0]).is_ok(), "box tolerance 1e-12");
    assert_eq!(law.evaluate(&[1.0 + 1e-11, 0.0, 0.0]), Err(Fallback::OutsideBox));
    assert_eq!(law.evaluate(&[0.0, -1.5, 0.0]), Err(Fallback::OutsideBox));
    assert_eq!(law.evaluate(&[0.0, 0.0, f64::INFINITY]), Err(Fallback::NonFinite));
    assert_eq!(law.evaluate(&[f64::NAN, 0.0, 0.0]), Err(Fallback::NonFinite));
    let holey = slab_law(0.45, -0.3, 0.0, true);
    let law = ExplicitLaw::<3, 2>::from_bytes(&holey).unwrap();
    assert_eq!(law.evaluate(&[0.0, 0.0, 0.0]), Err(Fallback::NotCovered));
    assert_eq!(law.evaluate(&[0.7, 0.0, 0.0]).unwrap().region, 1);
}

#[test]
fn evaluation_does_not_allocate() {
    let bytes = slab_law(0.45, -0.3, 0.0, false);
    let law = ExplicitLaw::<3, 2>::from_bytes(&bytes).unwrap();
    let mut rng = SplitMix64::new(5);
    let xs: Vec<[f64; 3]> = (0..1000).map(|_| [rng.range(-1.2, 1.2), rng.range(-1.0, 1.0), 0.0]).collect();
    let before = ALLOCS.with(Cell::get);
    let mut acc = 0.0;
    let mut last = None;
    for x in &xs {
        if let Ok(e) = law.evaluate_from(x, last) {
            acc += e.u[0];
            last = Some(e.region);
        }
    }
    let after = ALLOCS.with(Cell::get);
    assert!(acc.is_finite());
    // The counter works: a Vec on this thread is seen.
    let v: Vec<u8> = std::hint::black_box(Vec::with_capacity(3));
    assert!(ALLOCS.with(Cell::get) > after && v.capacity() >= 3);
    assert_eq!(after - before, 0, "evaluate allocated");
}

/// Rewrites the trailing checksum after an edit.
fn reseal(b: &mut [u8]) {
    let n = b.len() - 8;
    let sum = fnv1a64(&b[..n]);
    b[n..].copy_from_slice(&sum.to_le_bytes());
}

#[test]
fn truncated_or_corrupted_buffers_give_typed_errors_never_panics() {
    let good = slab_law(0.45, -0.3, 0.0, false);
    assert!(ExplicitLaw::<3, 2>::from_bytes(&good).is_ok());
    // Every truncation.
    for len in 0..good.len() {
        let e = ExplicitLaw::<3, 2>::from_bytes(&good[..len]).unwrap_err();
        assert!(matches!(e, DecodeError::TooShort { .. } | DecodeError::Length { .. }), "{len}: {e:?}");
    }
    // An extra byte.
    let mut longer = good.clone();
    longer.push(0);
    assert!(matches!(ExplicitLaw::<3, 2>::from_bytes(&longer), Err(DecodeError::Length { .. })));
    // Every single-byte corruption is detected (magic/version first, else the checksum).
    for i in 0..good.len() {
        for flip in [0x01u8, 0x80, 0xff] {
            let mut b = good.clone();
            b[i] ^= flip;
            assert!(ExplicitLaw::<3, 2>::from_bytes(&b).is_err(), "byte {i} ^ {flip:#x} accepted");
        }
    }
    let mut b = good.clone();
    b[0] = b'X';
    assert_eq!(ExplicitLaw::<3, 2>::from_bytes(&b).unwrap_err(), DecodeError::BadMagic);
    let mut b = good.clone();
    b[8] = 2;
    assert_eq!(ExplicitLaw::<3, 2>::from_bytes(&b).unwrap_err(), DecodeError::UnsupportedVersion(2));
    // Dimension mismatch with the reader's const parameters.
    assert_eq!(
        ExplicitLaw::<2, 2>::from_bytes(&good).unwrap_err(),
        DecodeError::DimensionMismatch { nx: 3, nu: 2 }
    );
    // Checksum-valid but inconsistent content.
    let edit = |f: &dyn Fn(&mut Vec<u8>)| {
        let mut b = good.clone();
        f(&mut b);
        reseal(&mut b);
        ExplicitLaw::<3, 2>::from_bytes(&b).unwrap_err()
    };
    // Huge counts must not overflow.
    assert!(matches!(
        edit(&|b| b[20..24].copy_from_slice(&u32::MAX.to_le_bytes())),
        DecodeError::Length { .. }
    ));
    assert!(matches!(
        edit(&|b| b[24..28].copy_from_slice(&u32::MAX.to_le_bytes())),
        DecodeError::Length { .. }
    ));
    assert_eq!(edit(&|b| b[36] = 4), DecodeError::BadFlags(4));
    // A NaN in H_all (first row starts after header, box, 3 bounding boxes).
    let h_off = HEADER_LEN + 48 + 3 * 48;
    assert_eq!(
        edit(&|b| b[h_off..h_off + 8].copy_from_slice(&f64::NAN.to_le_bytes())),
        DecodeError::NonFinite
    );
    // lo ≥ hi in the box.
    assert_eq!(
        edit(&|b| b[HEADER_LEN..HEADER_LEN + 8].copy_from_slice(&2.0f64.to_le_bytes())),
        DecodeError::BadBox
    );
    // Row offsets (after H 4×3, k 4, F 3×2×3, g 3×2 reals): make them non-monotone.
    let rows_off = h_off + 8 * (12 + 4 + 18 + 6);
    assert_eq!(
        edit(&|b| b[rows_off + 4..rows_off + 8].copy_from_slice(&9u32.to_le_bytes())),
        DecodeError::BadOffsets
    );
    // A neighbour index out of range (after 2 × 4 offsets).
    let nbr = rows_off + 32;
    assert_eq!(edit(&|b| b[nbr..nbr + 4].copy_from_slice(&3u32.to_le_bytes())), DecodeError::BadNeighbour);
}

#[test]
fn owned_buffer_views_equal_the_borrowed_view() {
    let bytes = slab_law(0.3, 0.2, -0.4, false);
    let owned = ExplicitLawBuf::<3, 2>::from_vec(bytes.clone()).unwrap();
    let view = ExplicitLaw::<3, 2>::from_bytes(&bytes).unwrap();
    let x = [0.1, -0.2, 0.3];
    assert_eq!(owned.view().evaluate(&x), view.evaluate(&x));
    assert_eq!(owned.view().region_law(1), view.region_law(1));
    assert_eq!(view.region_law(3), None);
    assert_eq!(view.region_rows(1), Some(1..3));
    assert!(ExplicitLawBuf::<3, 2>::from_vec(vec![1, 2, 3]).is_err());
}

#[test]
fn the_grid_picks_the_nearest_node_within_radius_one_or_reports_off_grid() {
    // §11.3: v_r ∈ {0.1, …, 0.6}, ω_r ∈ {−1.0, …, 1.0}; δ = half the spacing.
    let grid = SchedulingGrid::new(0.1, 0.1, 6, -1.0, 0.1, 21).unwrap();
    assert_eq!(grid.n_nodes(), 126);
    let node = grid.locate(0.45 - 0.049, -0.3).unwrap();
    assert!((node.v_r - 0.4).abs() < 1e-12 && (node.omega_r + 0.3).abs() < 1e-12);
    // Brute force over all nodes.
    let mut rng = SplitMix64::new(9);
    let (mut on, mut off) = (0, 0);
    for _ in 0..20_000 {
        let (v, w) = (rng.range(0.0, 0.7), rng.range(-1.1, 1.1));
        let best = (0..grid.n_nodes())
            .map(|i| {
                let (nv, nw) = grid.node(i).unwrap();
                (i, ((v - nv) / 0.05).powi(2) + ((w - nw) / 0.05).powi(2))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        match grid.locate(v, w) {
            Ok(n) => {
                assert!(best.1 <= 1.0 + 1e-9);
                assert_eq!(n.index, best.0);
                assert!((n.distance2 - best.1).abs() < 1e-9);
                on += 1;
            }
            Err(f) => {
                assert_eq!(f, Fallback::OffGrid);
                assert!(best.1 > 1.0 - 1e-9, "({v}, {w}) is {} from node {}", best.1, best.0);
                off += 1;
            }
        }
    }
    assert!(on > 1000 && off > 1000, "{on} on, {off} off");
    // Between four nodes (Δ = δ on both axes: metric 2) is off grid; so is outside the envelope.
    assert_eq!(grid.locate(0.45, -0.25), Err(Fallback::OffGrid));
    assert_eq!(grid.locate(0.9, 0.0), Err(Fallback::OffGrid));
    assert_eq!(grid.locate(f64::NAN, 0.0), Err(Fallback::NonFinite));
    assert!(SchedulingGrid::new(0.1, 0.0, 6, -1.0, 0.1, 21).is_err());
    assert!(SchedulingGrid::new(0.1, 0.1, 0, -1.0, 0.1, 21).is_err());
}

#[test]
fn a_schedule_never_reuses_a_law_for_another_operating_point() {
    // §15 item 13: 2 × 3 nodes, each law tagged by its own offset c = node index.
    let grid = SchedulingGrid::new(0.2, 0.2, 2, -0.3, 0.3, 3).unwrap();
    let buffers: Vec<Vec<u8>> = (0..6)
        .map(|i| {
            let (v, w) = grid.node(i).unwrap();
            slab_law(v, w, i as f64, false)
        })
        .collect();
    let laws: Vec<ExplicitLaw<'_, 3, 2>> =
        buffers.iter().map(|b| ExplicitLaw::from_bytes(b).unwrap()).collect();
    let sched = ScheduledLaw::new(grid, &laws).unwrap();
    let x = [0.1, 0.0, 0.0];
    for i in 0..6 {
        let (v, w) = grid.node(i).unwrap();
        let e = sched.evaluate(v + 0.01, w - 0.02, &x, None).unwrap();
        assert_eq!(e.node.index, i);
        assert_eq!(e.eval.u[1], i as f64, "the law of node {i} answered");
        assert_eq!(sched.law(i).unwrap().operating_point(), (v, w));
    }
    // A law built for (0.45, −0.3) queried far from every node: off grid, not reused.
    assert_eq!(sched.evaluate(0.45, -0.3 + 0.16, &x, None).unwrap_err(), Fallback::OffGrid);
    assert_eq!(sched.evaluate(0.2, 0.0, &[5.0, 0.0, 0.0], None).unwrap_err(), Fallback::OutsideBox);
    // Laws in the wrong slots, or too few, are refused at construction.
    let mut swapped = laws.clone();
    swapped.swap(0, 1);
    assert!(ScheduledLaw::new(grid, &swapped).is_err());
    assert!(ScheduledLaw::new(grid, &laws[..5]).is_err());
}
