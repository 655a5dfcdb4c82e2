//! `bench --sweep --replot` redraws the scaling figure from a sweep's CSV and measures nothing;
//! a CSV it cannot read is refused naming the file and the row (exit 2).

mod common;
use common::{run, stderr, tmp};

const CSV: &str = "scheme,samples,steps,ns_per_sample_step,pairs_per_s,cell_updates_per_s,bytes_per_sample,threads\n\
elpmp,1000,200,3.1e2,1e8,0e0,3e2,2\n\
elpmp,10648,187,2.8e2,1e8,0e0,3e2,2\n\
bquick,1000,200,2.5e1,0e0,1e8,2e2,2\n\
bquick,10648,187,1.6e1,0e0,1e8,2e2,2\n";

#[test]
fn replot_redraws_the_figure_from_the_csv_and_refuses_a_bad_one() {
    let dir = tmp();
    let d = dir.path().to_str().unwrap();
    std::fs::write(dir.path().join("scaling.csv"), CSV).unwrap();
    let o = run(&["bench", "--sweep", "--replot", "--out", d]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::metadata(dir.path().join("fig_scaling.png")).unwrap().len() > 10_000);
    // the CSV is read, not rewritten
    assert_eq!(std::fs::read_to_string(dir.path().join("scaling.csv")).unwrap(), CSV);
    std::fs::write(dir.path().join("scaling.csv"), CSV.replace("2.8e2", "fast")).unwrap();
    let o = run(&["bench", "--sweep", "--replot", "--out", d]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("scaling.csv") && e.contains("row 3") && e.contains("`fast`"), "{e}");
    // --replot alone is a usage error
    assert_eq!(run(&["bench", "--replot"]).status.code(), Some(2));
}
