//! Benchmark: simulation of 6 ships for 200 s (target under 50 ms in release), linear and ship
//! model, constant, random and sawtooth delays; and `simulate_system` on the reduced Fig. 2
//! system as `certify` calls it, next to the `rightmost_roots` call that sizes its horizon (not
//! simulation code: printed so that its share of the cross-checks is known). Wall time, best
//! and mean of the repetitions. Run with `cargo bench --bench simulate`.

use std::time::Instant;

use delaycert::model::scenario::{DelayProfileSpec, ModelKind, Scenario};
use delaycert::model::{closed_loop::closed_loop, Formulation};
use delaycert::simulate::{
    rightmost_root, simulate_fleet, simulate_system, SimSettings, SystemRunOptions,
};
use delaycert::spectral::rightmost_roots;

fn time<T>(label: &str, reps: usize, mut f: impl FnMut() -> T) {
    let _ = f(); // warm-up
    let mut best = f64::INFINITY;
    let mut total = 0.0;
    for _ in 0..reps {
        let t0 = Instant::now();
        std::hint::black_box(f());
        let dt = t0.elapsed().as_secs_f64() * 1e3;
        best = best.min(dt);
        total += dt;
    }
    // A closed pipe (`| head`) ends the output quietly.
    use std::io::Write as _;
    let _ = writeln!(
        std::io::stdout(),
        "{label:<58} best {best:8.2} ms   mean {:8.2} ms",
        total / reps as f64
    );
}

fn main() {
    // Fig. 2 graph of the paper (six ships), gains of Case II.
    let fleet = delaycert::model::examples::tao2025_fig2(vec![0.8; 6]).expect("Fig. 2 fleet");
    let sc = Scenario {
        duration: 200.0,
        duration_given: true,
        ..Default::default()
    };
    let base = SimSettings {
        delay: 1.2,
        ..Default::default()
    };
    time("6 ships, 200 s, linear, constant delay 1.2 s", 20, || {
        simulate_fleet(&fleet, &sc, &base).unwrap()
    });
    let ship = SimSettings {
        model: Some(ModelKind::Ship),
        ..base.clone()
    };
    time("6 ships, 200 s, ship, constant delay 1.2 s", 20, || {
        simulate_fleet(&fleet, &sc, &ship).unwrap()
    });
    let rnd = SimSettings {
        profile: Some(DelayProfileSpec::PerLink {
            low: 0.7,
            high: 1.2,
            period: Some(1.0),
        }),
        ..ship.clone()
    };
    time(
        "6 ships, 200 s, ship, per-link random delay 0.7-1.2 s",
        20,
        || simulate_fleet(&fleet, &sc, &rnd).unwrap(),
    );
    let saw = SimSettings {
        profile: Some(DelayProfileSpec::Sawtooth {
            height: 1.2,
            period: 1.2,
        }),
        ..base.clone()
    };
    time(
        "6 ships, 200 s, linear, sawtooth (sampled) 1.2 s",
        20,
        || simulate_fleet(&fleet, &sc, &saw).unwrap(),
    );
    let rec = SimSettings {
        record: true,
        ..base.clone()
    };
    time(
        "6 ships, 200 s, linear, recording the time series",
        20,
        || simulate_fleet(&fleet, &sc, &rec).unwrap(),
    );
    let sys = closed_loop(&fleet, Formulation::Reduced);
    time(
        "simulate_system, Fig. 2 reduced (N = 11), tau = 1.77 s, auto",
        5,
        || simulate_system(&sys, 1.77, &SystemRunOptions::default()).unwrap(),
    );
    time(
        "simulate_system, Fig. 2 reduced, tau = 2.678 s (1.05 tau*)",
        5,
        || {
            simulate_system(
                &sys,
                2.678,
                &SystemRunOptions {
                    expected_rate: Some(0.01),
                    ..Default::default()
                },
            )
            .unwrap()
        },
    );
    // The two cross-checks exactly as `certify` runs them on Fig. 2: the rightmost root (not
    // simulation code; reported so its share is known), then the run sized by its rate.
    for (label, tau) in [
        ("certified 1.7699 s", 1.769_853_8),
        ("1.05 tau* = 2.6803 s", 2.680_283_8),
    ] {
        time(
            &format!("certify cross-check at {label}: rightmost_roots"),
            5,
            || rightmost_roots(&sys, tau, 1).unwrap(),
        );
        time(
            "  the same root by modes (simulate::rightmost_root)",
            20,
            || rightmost_root(&fleet, tau).unwrap(),
        );
        let root = rightmost_roots(&sys, tau, 1).unwrap()[0].re;
        let opts = SystemRunOptions {
            expected_rate: Some(root),
            ..Default::default()
        };
        time(
            &format!("certify cross-check at {label}: simulate_system"),
            5,
            || simulate_system(&sys, tau, &opts).unwrap(),
        );
    }
}
