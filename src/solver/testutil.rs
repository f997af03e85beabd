//! Seeded random instances for the unit tests (no `rand` dependency).

use super::{Action, Problem};

pub struct Lcg(u64);

impl Lcg {
    pub fn new(seed: u64) -> Lcg {
        Lcg(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03)
    }
    pub fn next(&mut self) -> u64 {
        // SplitMix64.
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    pub fn below(&mut self, n: u64) -> u64 {
        self.next() % n
    }
}

/// A random asymmetric instance; small integer costs so that ties are common.
pub fn random_problem(seed: u64, n: usize, k: usize) -> Problem {
    let mut r = Lcg::new(seed);
    let int = r.below(2) == 0;
    let val = |r: &mut Lcg, hi: u64| {
        if int {
            r.below(hi + 1) as f64
        } else {
            // Not dyadic, so sums round and exercise the bit-exact reconstruction.
            (r.below(1 << 20) as f64 / 1_000_003.0) * hi as f64
        }
    };
    let start: Vec<f64> = (0..k).map(|_| val(&mut r, 9)).collect();
    let mut nav = vec![0.0; k * k];
    for i in 0..k {
        for j in 0..k {
            if i != j {
                nav[i * k + j] = val(&mut r, 9);
            }
        }
    }
    let end = (r.below(2) == 0).then(|| (0..k).map(|_| val(&mut r, 9)).collect());
    let mut actions = Vec::new();
    for o in 0..n {
        let m = 1 + r.below(3.min(k as u64)) as usize;
        for _ in 0..m {
            let base = r.below(k as u64) as usize;
            let cost = val(&mut r, 5);
            actions.push(Action::new(o, base, cost));
        }
    }
    Problem::new(n, k, start, nav, end, actions).expect("valid random problem")
}

/// A [`random_problem`] whose actions get random blockers (0-2 other objects each, at a
/// per-instance density, none at density 0) and, for some, a second action at the same
/// base with other blockers and cost, so that Pareto options and blocker cycles (hence
/// unclearable objects) both occur.
pub fn random_blocked_problem(seed: u64, n: usize, k: usize) -> Problem {
    let p = random_problem(seed, n, k);
    let mut r = Lcg::new(seed ^ 0x0B10_C4E5);
    let density = r.below(4);
    let mut actions = Vec::new();
    for a in p.actions {
        let copies = if r.below(4) == 0 { 2 } else { 1 };
        for c in 0..copies {
            let mut b = a.clone();
            if c > 0 {
                b.cost = (a.cost * 0.5 + r.below(3) as f64).max(0.0);
            }
            if n > 1 && r.below(4) < density {
                for _ in 0..1 + r.below(2) {
                    let m = r.below(n as u64) as usize;
                    if m != b.object && !b.blockers.contains(&m) {
                        b.blockers.push(m);
                    }
                }
            }
            actions.push(b);
        }
    }
    Problem::new(n, k, p.start_nav, p.nav, p.end_nav, actions).expect("valid blocked problem")
}

/// A [`random_problem`] (or [`random_blocked_problem`] when `blocked`) with a tray:
/// capacity 1..=3 (sometimes unlimited), loads 1..=2 (capped), one or two drop-offs
/// (sometimes none, then capacities that fit the loads); `end_nav` is dropped when there
/// are drop-offs.
pub fn random_tray_problem(seed: u64, n: usize, k: usize, blocked: bool) -> Problem {
    let mut p = if blocked {
        random_blocked_problem(seed, n, k)
    } else {
        random_problem(seed, n, k)
    };
    let mut r = Lcg::new(seed ^ 0x0007_AA11);
    let d = [1usize, 2, 1, 2, 0][r.below(5) as usize];
    let cap = if r.below(6) == 0 {
        None
    } else {
        Some(1 + r.below(3) as u32)
    };
    for a in &mut p.actions {
        a.load = (1 + r.below(2) as u32).min(cap.unwrap_or(2));
    }
    let cap = if d == 0 {
        // Make the total fit, so that the problem is feasible.
        let (lo, _) = p.load_range();
        cap.map(|c| c.max(lo as u32))
    } else {
        cap
    };
    let row = |r: &mut Lcg| -> Vec<f64> { (0..k).map(|_| r.below(8) as f64 + 0.5).collect() };
    let dropoffs = (0..d)
        .map(|_| crate::solver::Dropoff {
            start_nav: r.below(5) as f64,
            to_nav: row(&mut r),
            from_nav: row(&mut r),
            unload: r.below(3) as f64,
        })
        .collect();
    if d > 0 {
        p.end_nav = None;
    }
    p.with_tray(crate::solver::Tray {
        capacity: cap,
        dropoffs,
    })
    .expect("valid tray problem")
}

/// Two bases, two objects; object 1 reachable from both.
pub fn tiny() -> Problem {
    Problem::new(
        2,
        2,
        vec![1.0, 2.0],
        vec![0.0, 3.0, 4.0, 0.0],
        Some(vec![0.5, 0.25]),
        vec![
            Action::new(0, 0, 5.0),
            Action::new(1, 1, 6.0),
            Action::new(1, 0, 7.0),
        ],
    )
    .unwrap()
}
