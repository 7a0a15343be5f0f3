//! Measures how the contact-force σ depends on the contact-wire irregularity's RMS, over
//! several seeds, and how much of the asked-for irregularity the static shape holds.
//!
//! ```text
//! cargo run --release --example irregularity_sigma -- [SEEDS] [CASE] [SPEED_KMH] [RMS_MM,...]
//! ```
//! (default: 8 seeds, en50318, 300 km/h, 0.5,1,2 mm; band 2–50 m).
//!
//! For each level and seed: Fm and σ of the filtered force over the analysis window; the
//! same for the mirrored profile (−dz, given as points on every node, so identical at the
//! droppers); the RMS departure from the regular line's filtered force; the RMS of the
//! profile at the droppers and of the static contact wire's departure from the regular
//! line's static shape (over the whole line and over the analysis window). Per level: mean
//! and spread of σ over the seeds, mean σ², and the mean of (σ₊² + σ₋²)/2 over each pair,
//! in which the term linear in dz cancels.

use pantocat::case::{Case, Irregularity};
use pantocat::catenary::CW_W;
use pantocat::catenary::irregularity::Profile;
use pantocat::dynamics::simulation::{self, Model, NoObserver};
use pantocat::report;

struct Run {
    mean_n: f64,
    std_n: f64,
    filtered: Vec<f64>,
    x_m: Vec<f64>,
    static_cw: Vec<f64>,
}

fn run(case: &Case) -> Result<Run, String> {
    let model = Model::build(case).map_err(|e| e.to_string())?;
    let result = simulation::run(&model, &mut NoObserver);
    if let Some(m) = result.end.reason() {
        return Err(m.to_string());
    }
    let a = report::analyse(&model, &result);
    let cf = a.summary.pantographs[0].contact_force;
    let cat = &model.catenary;
    let static_cw = (0..cat.n_nodes())
        .map(|i| cat.value(&cat.static_u, i, CW_W))
        .collect();
    Ok(Run {
        mean_n: cf.mean_n,
        std_n: cf.std_n,
        filtered: a.filtered_force_n[0].clone(),
        x_m: result.pantographs[0].x_m.clone(),
        static_cw,
    })
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v {
        s += x * x;
        n += 1;
    }
    (s / n.max(1) as f64).sqrt()
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0)).sqrt();
    (m, sd)
}

/// What every seed's run is compared with: the regular line and its geometry.
struct Setup {
    base: Case,
    regular: Run,
    x_nodes: Vec<f64>,
    /// Nodes inside the analysis window.
    in_window: Vec<usize>,
    /// Samples of the regular run inside the analysis window.
    samples: Vec<usize>,
    dropper_x: Vec<f64>,
    spacing_m: f64,
}

/// One seed's row at one level: σ of the profile and of its mirror, and the static
/// departure over the line; None (printed) if the statics refuse either.
fn one_seed(st: &Setup, level: f64, seed: u64) -> Option<(f64, f64, f64)> {
    let ir = Irregularity {
        seed,
        rms_m: level * 1e-3,
        wavelength_min_m: 2.0,
        wavelength_max_m: 50.0,
        profile_m: Vec::new(),
        profile_file: None,
        profile_file_points: Vec::new(),
        dropper_length_rms_m: 0.0,
    };
    let profile = Profile::of(&ir, st.base.line_length_m());
    // the part of the profile with wavelengths of at least two dropper spacings
    let long = match &profile {
        Profile::Random {
            length_m,
            first,
            amplitude_m,
            phases,
        } => {
            let n_long = (0..phases.len() as u64)
                .filter(|i| length_m / (first + i) as f64 >= 2.0 * st.spacing_m)
                .count();
            amplitude_m * (n_long as f64 / 2.0).sqrt()
        }
        _ => 0.0,
    };
    let at_droppers = rms(st.dropper_x.iter().map(|&x| profile.at(x)));
    let mut case = st.base.clone();
    case.irregularity = Some(ir.clone());
    let mut mirror = st.base.clone();
    mirror.irregularity = Some(Irregularity {
        rms_m: 0.0,
        profile_m: st.x_nodes.iter().map(|&x| [x, -profile.at(x)]).collect(),
        ..ir
    });
    let (a, b) = match (run(&case), run(&mirror)) {
        (Ok(a), Ok(b)) => (a, b),
        (a, b) => {
            println!(
                "{level:>6} {seed:>4}  refused: {}",
                a.err().or(b.err()).unwrap_or_default()
            );
            return None;
        }
    };
    let regular = &st.regular;
    let departure = rms(st
        .samples
        .iter()
        .map(|&i| a.filtered[i] - regular.filtered[i]));
    let dev = |set: &mut dyn Iterator<Item = usize>| {
        rms(set.map(|i| a.static_cw[i] - regular.static_cw[i]))
    };
    let dl = dev(&mut (0..st.x_nodes.len()));
    let dw = dev(&mut st.in_window.iter().copied());
    println!(
        "{level:>6} {seed:>4} {:>7.2} {:>7.2} {:>14.2} {:>12.2} {:>18.3} {:>19.3} {:>21.3} {:>13.3}",
        a.mean_n,
        a.std_n,
        b.std_n,
        departure,
        at_droppers * 1e3,
        dl * 1e3,
        dw * 1e3,
        long * 1e3
    );
    Some((a.std_n, b.std_n, dl))
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let seeds: u64 = args.first().and_then(|s| s.parse().ok()).unwrap_or(8);
    let name = args.get(1).map(String::as_str).unwrap_or("en50318");
    let speed: f64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(300.0);
    let levels: Vec<f64> = args
        .get(3)
        .map(|s| s.split(',').filter_map(|v| v.parse().ok()).collect())
        .unwrap_or_else(|| vec![0.5, 1.0, 2.0]);
    let (mut base, _) = Case::load(name).expect("case");
    base.run.speed_kmh = speed;
    base.irregularity = None;
    let regular = run(&base).expect("regular run");
    let model = Model::build(&base).unwrap();
    let cat = &model.catenary;
    let x_nodes = cat.node_x_m.clone();
    let [wa, wb] = base.analysis_window_m();
    let st = Setup {
        in_window: (0..x_nodes.len())
            .filter(|&i| x_nodes[i] >= wa && x_nodes[i] <= wb)
            .collect(),
        samples: (0..regular.x_m.len())
            .filter(|&i| regular.x_m[i] >= wa && regular.x_m[i] <= wb)
            .collect(),
        dropper_x: cat.droppers.iter().map(|d| d.x_m).collect(),
        spacing_m: base.mean_dropper_spacing_m(),
        x_nodes,
        regular,
        base,
    };
    println!(
        "{name} at {speed} km/h, band 2-50 m, {seeds} seeds; regular line: Fm {:.2} N, sigma {:.2} N; mean dropper spacing {:.2} m",
        st.regular.mean_n, st.regular.std_n, st.spacing_m
    );
    println!(
        "rms_mm seed   Fm_N  sigma_N  sigma_mirror_N  departure_N  dz_at_droppers_mm  static_dev_line_mm  static_dev_window_mm  long_part_mm"
    );
    for &level in &levels {
        let rows: Vec<(f64, f64, f64)> = (1..=seeds)
            .filter_map(|seed| one_seed(&st, level, seed))
            .collect();
        let refused = seeds as usize - rows.len();
        let sig: Vec<f64> = rows.iter().map(|r| r.0).collect();
        let sig2: Vec<f64> = rows.iter().map(|r| r.0 * r.0).collect();
        let pair: Vec<f64> = rows.iter().map(|r| 0.5 * (r.0 * r.0 + r.1 * r.1)).collect();
        let dev_line: Vec<f64> = rows.iter().map(|r| r.2).collect();
        let (m, sd) = mean_sd(&sig);
        let (m2, _) = mean_sd(&sig2);
        let (mp, _) = mean_sd(&pair);
        let (md, _) = mean_sd(&dev_line);
        println!(
            "level {level} mm: {} runs ({refused} refused): sigma mean {m:.2} N, sd {sd:.2} N, min {:.2}, max {:.2}; sqrt(mean sigma^2) {:.2} N; sqrt(mean of pair means) {:.2} N (regular {:.2}); static departure {:.3} mm",
            sig.len(),
            sig.iter().copied().fold(f64::INFINITY, f64::min),
            sig.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            m2.sqrt(),
            mp.sqrt(),
            st.regular.std_n,
            md * 1e3
        );
    }
}
