//! The per-step CSV (`run --csv`) written by hand against the `csv` crate: `cargo run
//! --release --example csv_bench [CASE] [ROUNDS]`.
//!
//! Runs the case once (default en50318), then makes its per-step CSV `ROUNDS` times (default
//! 5) each way, alternately: `report::csv` (`write!` into one `String`) and a `csv::Writer`
//! fed the same fields (each formatted into one reused buffer, then `write_field`). Checks
//! that both give the same bytes; prints each round's time and the medians.

use pantocat::prelude::*;
use pantocat::report;
use std::fmt::Write as _;
use std::time::Instant;

/// The per-step CSV through the csv crate, the same columns as `report::csv`.
fn with_csv_crate(result: &RunResult, filtered: &[Vec<f64>]) -> String {
    let mut w =
        csv::WriterBuilder::new().from_writer(Vec::with_capacity(result.time_s.len() * 120));
    let mut head = vec![
        "step".to_string(),
        "time_s".into(),
        "x_m".into(),
        "contact_force_raw_n".into(),
        "contact_force_filtered_n".into(),
        "head_displacement_m".into(),
        "wire_displacement_m".into(),
    ];
    for p in 1..result.pantographs.len() {
        let k = p + 1;
        head.extend([
            format!("x{k}_m"),
            format!("contact_force{k}_raw_n"),
            format!("contact_force{k}_filtered_n"),
            format!("head{k}_displacement_m"),
            format!("wire{k}_displacement_m"),
        ]);
    }
    w.write_record(&head).unwrap();
    let mut buf = String::new();
    let mut field = |w: &mut csv::Writer<Vec<u8>>, v: &dyn std::fmt::Display| {
        buf.clear();
        let _ = write!(buf, "{v}");
        w.write_field(&buf).unwrap();
    };
    for (i, t) in result.time_s.iter().enumerate() {
        field(&mut w, &i);
        field(&mut w, t);
        for (p, h) in result.pantographs.iter().enumerate() {
            for v in [
                h.x_m[i],
                h.contact_force_n[i],
                filtered[p][i],
                h.head_m[i],
                h.wire_m[i],
            ] {
                field(&mut w, &v);
            }
        }
        w.write_record(None::<&[u8]>).unwrap();
    }
    String::from_utf8(w.into_inner().unwrap()).unwrap()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> pantocat::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map_or("en50318", String::as_str);
    let rounds: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(5);
    let run = pantocat::simulate(&Case::builtin(name)?, &mut NoObserver)?;
    let (r, f) = (&run.result, &run.filtered_force_n);
    let a = report::csv(r, f);
    assert_eq!(a, with_csv_crate(r, f), "the two CSVs differ");
    println!(
        "{name}: {} rows, {:.1} MB; {rounds} rounds, alternately",
        r.time_s.len(),
        a.len() as f64 / 1e6
    );
    println!("round  write! ms  csv crate ms  crate/write!");
    let (mut ta, mut tb, mut ratio) = (Vec::new(), Vec::new(), Vec::new());
    for k in 0..rounds {
        let t = Instant::now();
        let x = report::csv(r, f);
        let da = t.elapsed().as_secs_f64() * 1e3;
        let t = Instant::now();
        let y = with_csv_crate(r, f);
        let db = t.elapsed().as_secs_f64() * 1e3;
        assert_eq!(x.len(), y.len());
        println!("{:>5} {:>10.2} {:>13.2} {:>13.2}", k + 1, da, db, db / da);
        ta.push(da);
        tb.push(db);
        ratio.push(db / da);
    }
    println!(
        "median {:>9.2} {:>13.2} {:>13.2}",
        median(ta),
        median(tb),
        median(ratio)
    );
    Ok(())
}
