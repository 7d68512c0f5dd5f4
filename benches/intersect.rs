//! Nanoseconds per intersection test: every formulation × every precision of the one list.
//!
//! The rays and primitives are the test kit's seeded queries ([`raycheck::testkit::queries::query`],
//! seed [`SEED`], magnitude 1): for each shape kind the first [`QUERIES`] queries, every second one
//! turned around, a fixed mix of hitting and missing rays (the hit count per formulation and precision is printed after
//! criterion's report). Each query is cast to the precision once, outside the timing, as a
//! scene in that precision would hold it; one benchmark iteration runs the formulation on every
//! query of its kind, so criterion's time per iteration divided by [`QUERIES`] is the time per
//! test (its `Throughput::Elements` says the same as elements per second). Single thread.
//!
//! Criterion writes `target/criterion/intersect/<primitive>_<method>/<precision>/new/estimates.json`;
//! reports read those rather than time the tests a second way.
//!
//! ```text
//! cargo bench --bench intersect                                    # everything (~4 min)
//! RAYCHECK_BENCH_PRECISIONS=f32,f64 cargo bench --bench intersect  # a subset of precisions
//! cargo bench --bench intersect -- triangle                        # one primitive
//! ```

use std::collections::BTreeMap;
use std::sync::Mutex;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput};
use raycheck::geometry::Ray;
use raycheck::real::{Precision, Real};
use raycheck::shapes::{Formulation, Shape, ShapeKind};
use raycheck::testkit::queries::query;
use raycheck::with_real;

/// The queries' seed (fixed: every run times the same rays).
const SEED: u64 = 0x5EED_BE4C;
/// Queries per shape kind.
const QUERIES: u64 = 256;

/// Hits per (formulation, precision), for the table printed at the end.
static HITS: Mutex<BTreeMap<(String, String), u64>> = Mutex::new(BTreeMap::new());

/// The precisions to run: `RAYCHECK_BENCH_PRECISIONS` (comma-separated names) or all of the list.
fn precisions() -> Vec<Precision> {
    match std::env::var("RAYCHECK_BENCH_PRECISIONS") {
        Ok(s) => s
            .split(',')
            .map(|p| {
                Precision::parse(p.trim())
                    .unwrap_or_else(|e| panic!("RAYCHECK_BENCH_PRECISIONS: {e}"))
            })
            .collect(),
        Err(_) => Precision::ALL.to_vec(),
    }
}

/// The kind's queries cast to `R`. The generator aims its rays at the primitive; every second
/// query is turned around (`d → −d`, the same origin), which misses unless the origin is inside
/// a closed surface or the primitive lies on both sides: a fixed mix of hits and misses, so
/// neither the hit path nor the early-out path alone is timed.
fn queries<R: Real>(kind: ShapeKind) -> Vec<(Shape<R>, Ray<R>)> {
    (0..QUERIES)
        .map(|i| {
            let (s, mut r) = query(kind, 1.0, SEED, i);
            if i % 2 == 1 {
                r = Ray::new(r.o.clone(), -&r.d);
            }
            (s.cast::<R>(), r.cast::<R>())
        })
        .collect()
}

/// One benchmark per formulation of every kind, in precision `R`.
fn bench_precision<R: Real>(c: &mut Criterion) {
    let mut g = c.benchmark_group("intersect");
    // MPFR tests cost up to tens of microseconds: few, short samples keep the whole run to
    // minutes, and criterion's confidence interval says how well each figure is known.
    g.sample_size(10);
    g.warm_up_time(Duration::from_millis(300));
    g.measurement_time(Duration::from_secs(1));
    g.throughput(Throughput::Elements(QUERIES));
    let (t_min, t_max) = (R::zero(), R::infinity());
    for kind in ShapeKind::ALL {
        let qs = queries::<R>(kind);
        for f in Formulation::ALL.into_iter().filter(|f| f.kind() == kind) {
            let hits = qs
                .iter()
                .filter(|(s, r)| s.intersect(f, r, &t_min, &t_max).is_some())
                .count() as u64;
            HITS.lock()
                .expect("hit table")
                .insert((f.to_string(), R::NAME.to_string()), hits);
            let id = BenchmarkId::new(f.to_string().replace('/', "_"), R::NAME);
            g.bench_function(id, |b| {
                b.iter(|| {
                    for (s, r) in &qs {
                        std::hint::black_box(s.intersect(f, r, &t_min, &t_max));
                    }
                });
            });
        }
    }
    g.finish();
}

fn main() {
    // MPFR allocates as it does in the CLI (through the per-thread block cache).
    raycheck::real::mp_alloc::install();
    let mut c = Criterion::default().configure_from_args();
    for p in precisions() {
        with_real!(p, R => bench_precision::<R>(&mut c));
    }
    c.final_summary();
    let hits = HITS.lock().expect("hit table");
    if !hits.is_empty() {
        println!(
            "\nhits of {QUERIES} seeded queries (seed {SEED:#x}) per formulation and precision:"
        );
        for ((f, p), h) in hits.iter() {
            println!("  {f:<28} {p:<8} {h}");
        }
    }
}
