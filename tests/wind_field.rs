//! The wind field's exact properties (issue 18's acceptance): frozen advection (a point Δx
//! downstream sees the upstream series delayed by Δx/U), the profile's mean at two heights,
//! a gust's peak and length; and the cable's stations (the field exactly at the stations,
//! linear in arc length between them).

use cablesweep::scenario::Wind;
use cablesweep::trajectory::Vec3;
use cablesweep::wind::{Stations, WindField};

fn field(text: &str) -> WindField {
    WindField::new(&toml::from_str::<Wind>(text).unwrap())
}

const TURBULENT_GUSTY: &str = "vector_mps = [12.0, 0.0, -5.0]\n\
    turbulence = { model = \"von_karman\", sigma_mps = [2.0, 1.0, 1.5], length_scale_m = 80.0, seed = 11 }\n\
    gusts = [{ shape = \"one_minus_cosine\", amplitude_mps = [3.0, 1.0, -2.0], length_m = 40.0, start_s = 0.3 }]\n\
    profile = { law = \"power\", exponent = 0.2, reference_height_m = 10.0, ground_height_m = -30.0 }\n";

#[test]
fn frozen_advection_delays_the_upstream_series_by_dx_over_u() {
    let f = field(TURBULENT_GUSTY);
    let v = Vec3::new(12.0, 0.0, -5.0);
    let (u, e1) = (v.norm(), v.normalize());
    let x0 = Vec3::new(-20.0, 4.0, 7.0);
    for dx in [0.5, 13.0, 130.0] {
        // downstream along the (horizontal) mean wind: the same height, so the same mean
        let x1 = x0 + e1 * dx;
        let delay = dx / u;
        for i in 0..200 {
            let t = 0.05 * i as f64;
            let up = f.velocity(&x0, t);
            let down = f.velocity(&x1, t + delay);
            // 1e-9 m/s (the bound): the phases k·x − ωt agree to rounding of
            // arguments of order |k||x| ≈ 1e3 rad, i.e. 1e-13 rad, times σ
            assert!(
                (down - up).norm() < 1e-9,
                "Δx = {dx} m, t = {t} s: {down:?} vs {up:?}"
            );
        }
    }
    // and it is not trivially constant: the series moves
    let a = f.velocity(&x0, 0.0);
    let b = f.velocity(&x0, 1.0);
    assert!((a - b).norm() > 1e-3);
}

#[test]
fn the_profile_gives_the_mean_at_two_heights() {
    let power = field(
        "vector_mps = [8.0, 0.0, 6.0]\n\
         profile = { law = \"power\", exponent = 0.2, reference_height_m = 10.0, ground_height_m = -5.0 }\n",
    );
    let v = Vec3::new(8.0, 0.0, 6.0);
    // at the reference height the mean is the wind given, whatever x1, x3
    let at_ref = power.velocity(&Vec3::new(100.0, 10.0, -40.0), 3.0);
    assert_eq!(at_ref, v);
    // at n2 = 40 (45 m above the ground, 15 m at the reference): (45/15)^0.2 = 3^0.2;
    // 1e-14 relative: pow's rounding
    let up = power.velocity(&Vec3::new(0.0, 40.0, 0.0), 0.0);
    let want = v * 3f64.powf(0.2);
    assert!(
        (up - want).norm() < 1e-14 * want.norm(),
        "{up:?} vs {want:?}"
    );
    let log = field(
        "vector_mps = [10.0, 0.0, 0.0]\n\
         profile = { law = \"log\", roughness_length_m = 0.05, reference_height_m = 0.0, ground_height_m = -10.0 }\n",
    );
    assert_eq!(
        log.velocity(&Vec3::new(0.0, 0.0, 0.0), 0.0),
        Vec3::new(10.0, 0.0, 0.0)
    );
    let low = log.velocity(&Vec3::new(0.0, -8.0, 0.0), 0.0);
    let want = 10.0 * (2.0f64 / 0.05).ln() / (10.0f64 / 0.05).ln();
    assert!((low.x - want).abs() < 1e-13 * want, "{} vs {want}", low.x);
    // nothing in the ground
    assert_eq!(
        log.velocity(&Vec3::new(0.0, -11.0, 0.0), 0.0),
        Vec3::zeros()
    );
}

#[test]
fn a_gust_has_its_peak_and_its_length() {
    // U = 10 along n1, so the wind frame is (n1, n2, n3); A = (3, 0, 1), ℓ = 20 m, the front
    // crosses x1 = 0 at t = 2 s. At x1 = 5 it arrives at 2.5 s, peaks at 3.5 s, leaves at 4.5 s.
    let f = field(
        "vector_mps = [10.0, 0.0, 0.0]\n\
         gusts = [{ shape = \"one_minus_cosine\", amplitude_mps = [3.0, 0.0, 1.0], length_m = 20.0, start_s = 2.0 }]\n",
    );
    let x = Vec3::new(5.0, 0.0, 0.0);
    let gust = |t: f64| f.velocity(&x, t) - Vec3::new(10.0, 0.0, 0.0);
    let peak = gust(3.5);
    // 1e-14: the peak is ½A(1 − cos π) = A up to the rounding of the shape and of ξ
    assert!((peak - Vec3::new(3.0, 0.0, 1.0)).norm() < 1e-14, "{peak:?}");
    let eps = 1e-9;
    assert_eq!(gust(2.5 - eps), Vec3::zeros());
    assert_eq!(gust(4.5 + eps), Vec3::zeros());
    assert!(gust(2.5 + eps).norm() > 0.0 && gust(4.5 - eps).norm() > 0.0);
    // the peak is the maximum: a fine scan never exceeds it
    let max = (0..=4000)
        .map(|i| gust(2.0 + 0.001 * i as f64).x)
        .fold(0.0_f64, f64::max);
    assert!(max <= 3.0 + 1e-14);
    // the length: the gust is felt for ℓ/U = 2 s, so a point 20 m further sees it 2 s later
    let x2 = Vec3::new(25.0, 0.0, 0.0);
    assert_eq!(
        f.velocity(&x2, 4.5 - eps) - Vec3::new(10.0, 0.0, 0.0),
        Vec3::zeros()
    );
    assert!((f.velocity(&x2, 5.5) - Vec3::new(13.0, 0.0, 1.0)).norm() < 1e-13);
}

#[test]
fn the_cable_sees_the_field_at_its_stations_and_linear_between() {
    let f = field(TURBULENT_GUSTY);
    let n = 23;
    // a wavy cable of 3 m links, stations every 10 m of arc length (link 0 excluded)
    let pos: Vec<Vec3> = (0..n)
        .map(|k| {
            Vec3::new(
                3.0 * k as f64,
                5.0 * (0.3 * k as f64).sin(),
                -0.5 * k as f64,
            )
        })
        .collect();
    let mut st = Stations::default();
    st.place(n, 10.0, |_| 3.0);
    let mut wind = vec![];
    let t = 0.8;
    st.sample(&f, &pos, t, &mut wind);
    let stations: Vec<usize> = (0..n).filter(|&k| st.station[k]).collect();
    // ends after P_0 at 3, 6, 9, 12, …: stations where ≥ 10 m has accumulated, and the tip
    assert_eq!(stations, vec![0, 4, 8, 12, 16, 20, 22]);
    for w in stations.windows(2) {
        let (a, b) = (w[0], w[1]);
        let ta = f.turbulence_at(&pos[a], t);
        let tb = f.turbulence_at(&pos[b], t);
        for k in a..=b {
            let s = (k - a) as f64 / (b - a) as f64; // equal links: arc length ∝ index
            let want = f.mean_at(&pos[k]) + f.gusts_at(&pos[k], t) + ta + (tb - ta) * s;
            // 1e-12 m/s: the same sums in the same order, the weight to rounding
            assert!(
                (wind[k] - want).norm() < 1e-12,
                "link {k}: {:?} vs {want:?}",
                wind[k]
            );
        }
    }
    // exactly the field at the stations
    for &k in &stations {
        assert!((wind[k] - f.velocity(&pos[k], t)).norm() < 1e-12);
    }
}

/// A hanging arc of ten 5 m links between a fixed Ĉ and a fixed tip, in turbulent gusty
/// sheared wind, no payout: both ends are known functions of time.
fn fixed_ends_scenario() -> cablesweep::scenario::Scenario {
    use cablesweep::scenario::{InitialCable, PointPath, Scenario, TipCondition};
    let mut sc = Scenario::paper_example();
    // points on a circular arc of radius 30 m through (0, 0, 0) and (40, 0, 0), sagging
    let (r, n) = (30.0_f64, 10);
    let half = (20.0_f64 / r).asin();
    let pts: Vec<[f64; 3]> = (0..=n)
        .map(|k| {
            let a = -half + 2.0 * half * k as f64 / n as f64;
            [20.0 + r * a.sin(), -(r * a.cos() - r * half.cos()), 0.0]
        })
        .collect();
    sc.platform_c.path = PointPath::Fixed { point_m: pts[0] };
    sc.platform_c.container_m = 0.0;
    sc.platform_c.tension_limit_n = 1e9;
    sc.tip = TipCondition::Fixed;
    sc.initial_cable = InitialCable::Polyline {
        points_m: pts,
        velocities_mps: None,
    };
    sc.events = Default::default();
    sc.simulation.t_end_s = 0.5;
    sc.simulation.snapshot_times_s = (1..=10).map(|i| 0.05 * i as f64).collect();
    sc.environment.wind = toml::from_str(TURBULENT_GUSTY).unwrap();
    sc
}

#[test]
fn the_gpu_runs_wind_columns_are_the_cpu_recorders_where_the_points_are_known() {
    // The kernel's series holds no cable points, so a GPU run's wind columns are computed on
    // the host from time alone (`wind_seen_of_series`): checked here against the CPU
    // recorder's columns on two scenarios, the paper's (tip on TP: only Ĉ known) and one
    // with both ends fixed (Ĉ and the tip known); mid-cable is never known.
    use cablesweep::backend::gpu::wind::wind_seen_of_series;
    use cablesweep::model::Model;
    use cablesweep::scenario::Scenario;
    use cablesweep::simulate::{simulate, RunOptions};
    let mut paper = Scenario::paper_example();
    paper.simulation.t_end_s = 0.3;
    paper.simulation.snapshot_times_s.clear();
    paper.environment.wind = toml::from_str(
        "vector_mps = [20.0, 0.0, 20.0]\n\
         turbulence = { model = \"von_karman\", sigma_mps = [4.1, 2.0, 3.3], length_scale_m = 60.0, seed = 7 }\n\
         gusts = [{ shape = \"one_minus_cosine\", amplitude_mps = [5.0, 1.0, -2.0], length_m = 30.0, start_s = 0.1 }]\n",
    )
    .unwrap();
    for (sc, tip_known) in [(paper, false), (fixed_ends_scenario(), true)] {
        let model = Model::new(&sc).unwrap();
        let opts = RunOptions {
            record: true,
            ..RunOptions::default()
        };
        let run = simulate(&model, &opts);
        assert!(run.summary.status.is_ok(), "{}", run.summary.reason);
        // the GPU's series: the grid rows, no wind
        let mut series: Vec<_> = run
            .timeseries
            .iter()
            .filter(|r| r.event.is_empty())
            .cloned()
            .map(|mut r| {
                r.wind_seen_mps = None;
                r
            })
            .collect();
        assert!(series.len() > 50, "{} grid rows", series.len());
        wind_seen_of_series(&model, &mut series);
        let cpu = run.timeseries.iter().filter(|r| r.event.is_empty());
        let (mut worst_tip, mut spread) = (0.0_f64, (f64::MAX, f64::MIN));
        for (host, cpu) in series.iter().zip(cpu) {
            let (h, c) = (host.wind_seen_mps.unwrap(), cpu.wind_seen_mps.unwrap());
            // Ĉ: the same function of the same (position, time), bit for bit
            assert_eq!(&h[..3], &c[..3], "Ĉ at t = {}", host.t_s);
            spread = (spread.0.min(c[0]), spread.1.max(c[0]));
            assert!(h[3..6].iter().all(|x| x.is_nan()), "mid-cable is not known");
            if tip_known {
                // the CPU's tip is the end of the link sum, held on the fixed point by the
                // acceleration-level constraint up to the integrator's drift (≈ 1e-8 m here,
                // bounded below on the snapshots: the tolerances' scale, rtol × 40 m); the
                // field's gradient is ≲ 10 s⁻¹ (the shortest modes: Σ|a||k|), so the
                // columns may differ by ~1e-7 m/s: 1e-6 m/s bounds that, and is below the
                // issue's deployment agreement (1e-6 relative of a ~13 m/s wind, 1.3e-5 m/s)
                // and far below the field's variation (the spread asserted below)
                for i in 6..9 {
                    worst_tip = worst_tip.max((h[i] - c[i]).abs());
                    assert!(
                        (h[i] - c[i]).abs() < 1e-6,
                        "tip at t = {}: host {} cpu {}",
                        host.t_s,
                        h[i],
                        c[i]
                    );
                }
            } else {
                assert!(
                    h[6..9].iter().all(|x| x.is_nan()),
                    "the tip on TP is not known"
                );
            }
        }
        if tip_known {
            // the tip's drift off the fixed point, at the snapshots (the columns' difference
            // above is the field's change over it)
            let fixed = match &sc.initial_cable {
                cablesweep::scenario::InitialCable::Polyline { points_m, .. } => points_m[10],
                _ => unreachable!("fixed_ends_scenario is a polyline"),
            };
            let drift = run
                .snapshots
                .iter()
                .filter(|p| p.point as usize == 10)
                .map(|p| (Vec3::new(p.x_m, p.y_m, p.z_m) - Vec3::from(fixed)).norm())
                .fold(0.0_f64, f64::max);
            assert!(
                drift < 1e-7,
                "the tip drifted {drift:e} m off its fixed point"
            );
            eprintln!("tip drift at the snapshots: {drift:.2e} m");
        }
        // not vacuous: the wind at Ĉ varies over the run (turbulence and gust)
        assert!(spread.1 - spread.0 > 0.5, "Ĉ's wind spread {spread:?}");
        eprintln!("tip known: {tip_known}, worst |host − cpu| at the tip {worst_tip:.2e} m/s");
    }
}

#[test]
fn an_intensity_is_sigma_over_the_mean_speed() {
    // |V| = 13 m/s (12, 0, −5): intensity I gives σ = 13·I, the same realisation as the σ form
    let by_sigma = field(
        "vector_mps = [12.0, 0.0, -5.0]\n\
         turbulence = { model = \"von_karman\", sigma_mps = [1.95, 0.65, 1.3], length_scale_m = 80.0, seed = 11 }\n",
    );
    let by_intensity = field(
        "vector_mps = [12.0, 0.0, -5.0]\n\
         turbulence = { model = \"von_karman\", intensity = [0.15, 0.05, 0.1], length_scale_m = 80.0, seed = 11 }\n",
    );
    let mut spread: f64 = 0.0;
    for i in 0..200 {
        let (x, t) = (Vec3::new(3.0 * i as f64, 1.0, -2.0), 0.05 * i as f64);
        let (a, b) = (by_sigma.velocity(&x, t), by_intensity.velocity(&x, t));
        // 1e-12 m/s: 13 × 0.15 and 1.95 differ by rounding at most
        assert!((a - b).norm() < 1e-12, "{a:?} vs {b:?}");
        spread = spread.max((a - by_sigma.mean).norm());
    }
    assert!(spread > 0.5, "the turbulence is there: {spread}");
}
