//! `gearsweep report` as a user meets it: a grid study's page (self-contained, its status
//! counts those of the dataset, a heat map, the base modes), the optimization section when
//! an optimization sits beside the dataset, and bad input.

use crate::common;

use std::path::{Path, PathBuf};

use common::gearsweep;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gearsweep-report-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn write_study(dir: &Path, axes_and_sampling: &str, extra: &str) -> PathBuf {
    let text = format!(
        "[study]\nname = \"rep\"\ndescription = \"a report test\"\nseed = 4\n{axes_and_sampling}\n\
         [analysis]\nsteady_state = \"periodic\"\nspeed_range_rpm = [780.0, 860.0]\n{extra}\n\
         [output]\ndir = \"{}\"\n",
        dir.join("data").display()
    );
    let path = dir.join("study.toml");
    std::fs::write(&path, text).unwrap();
    path
}

const GRID: &str = "[[axis]]\nkey = \"mesh.stiffness\"\nfrom = 2.31e6\nto = 9.24e6\ncount = 5\n\
    [[axis]]\nkey = \"shaft2.stiffness\"\nfrom = 19.95e3\nto = 79.8e3\ncount = 4\n\
    [sampling]\nmethod = \"grid\"\n";

#[test]
fn a_grid_study_gets_a_self_contained_page_with_its_counts_and_a_heat_map() {
    let dir = scratch("grid");
    let study = write_study(&dir, GRID, "");
    let o = gearsweep(&["run", study.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let data = dir.join("data");
    // Bad input first: nothing is written.
    let o = gearsweep(&[
        "report",
        data.to_str().unwrap(),
        "--metric",
        "dynamic_factr",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("dynamic_factr"), "{}", stderr(&o));
    assert!(!data.join("report").exists());
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let o = gearsweep(&["report", empty.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("study.toml"), "{}", stderr(&o));

    let o = gearsweep(&["report", data.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let html = std::fs::read_to_string(data.join("report/index.html")).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>"));
    for needle in [
        "Study rep",
        "a report test",
        "Variants by status",
        "dynamic_factor_max",
        "critical_margin",
        "The base design&#39;s modes",
        "API 684 separation, % (nearest)",
        "API 684 torsional rule over",
        "Best variants by dynamic_factor_max",
        "over the 5 x 4 grid",
    ] {
        assert!(
            html.contains(needle) || html.contains(&needle.replace("&#39;", "'")),
            "{needle}"
        );
    }
    // Self-contained: no script, nothing fetched, the Campbell PNG inline.
    assert!(!html.contains("<script"));
    assert!(!html.contains("src=\"http") && !html.contains("href=\"http"));
    assert!(html.contains("src=\"data:image/png;base64,"));
    // The status table's counts are the dataset's: 20 variants in all.
    let counts: usize = html
        .split("<th>variants</th></tr></thead><tbody>")
        .nth(1)
        .unwrap()
        .split("</tbody>")
        .next()
        .unwrap()
        .split("<td class=\"num\">")
        .skip(1)
        .map(|c| c.split('<').next().unwrap().parse::<usize>().unwrap())
        .sum();
    assert_eq!(counts, 20);
    // The report folder is the dataset's own: resuming the run still works.
    let o = gearsweep(&["run", study.to_str().unwrap(), "--resume", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Histogram, one scatter per axis for each of three metrics, a heat map each.
    assert!(
        html.matches("<svg").count() >= 3 * (1 + 2 + 1),
        "{}",
        html.matches("<svg").count()
    );
}

#[test]
fn an_optimization_beside_the_dataset_gets_its_section() {
    let dir = scratch("opt");
    let lhs = "[[axis]]\nkey = \"shaft2.stiffness\"\nfrom = 19.95e3\nto = 79.8e3\n\
        [[axis]]\nkey = \"mesh.stiffness\"\nfrom = 2.31e6\nto = 9.24e6\n\
        [sampling]\nmethod = \"lhs\"\nsamples = 24\n";
    let opt =
        "[optimize]\nsurrogate = \"kriging\"\nbatch = 2\nmax_evaluations = 2\nharmonics = 3\n";
    let study = write_study(&dir, lhs, opt);
    let s = study.to_str().unwrap();
    assert!(gearsweep(&["run", s, "--quiet"]).status.success());
    let o = gearsweep(&["optimize", s, "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let data = dir.join("data");
    let o = gearsweep(&["report", data.to_str().unwrap(), "--metric", "signal_rms"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let html = std::fs::read_to_string(data.join("report/index.html")).unwrap();
    assert!(html.contains("<h2>Optimization</h2>"));
    assert!(
        html.contains("Surrogate kriging, 2 true evaluations"),
        "{html:.0}"
    );
    assert!(html.contains("optimize/history.png"));
    assert!(html.contains("Best variants by signal_rms"));
    assert!(!html.contains("<h2>dynamic_factor_max</h2>"));
}

#[test]
fn a_study_with_input_files_is_reported_from_its_own_file_and_only_that() {
    let dir = scratch("inputs");
    std::fs::write(
        dir.join("load.csv"),
        "time_s,factor\n0.0,1.0\n0.4,1.02\n0.8,1.0\n",
    )
    .unwrap();
    let axes = "[[axis]]\ntorque = \"load\"\nprofiles = [{ kind = \"constant\" }, { kind = \"csv\", path = \"load.csv\" }]\n\
        [[axis]]\nkey = \"mesh.kv_ratio\"\nvalues = [0.1, 0.2]\n\
        [sampling]\nmethod = \"grid\"\n[simulation]\nt_end = 0.8\n";
    let text = format!(
        "[study]\nname = \"inputs\"\n{axes}\n[output]\ndir = \"{}\"\n",
        dir.join("data").display()
    );
    let study = dir.join("study.toml");
    std::fs::write(&study, &text).unwrap();
    let o = gearsweep(&["run", study.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let data = dir.join("data");
    let d = data.to_str().unwrap();
    // The copy cannot find load.csv beside it: exit 2, pointing to --study.
    let o = gearsweep(&["report", d]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--study"), "{}", stderr(&o));
    let o = gearsweep(&["report", d, "--study", study.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(data.join("report/index.html").exists());
    // Another study (here: an edited one) is refused.
    let edited = dir.join("edited.toml");
    std::fs::write(&edited, text.replace("[0.1, 0.2]", "[0.1, 0.3]")).unwrap();
    let o = gearsweep(&["report", d, "--study", edited.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("is not the study"), "{}", stderr(&o));
}

#[test]
fn the_api_684_table_takes_the_datasets_own_speed_range() {
    // Without analysis.speed_range_rpm a variant's margins and api684_separation are taken at
    // its own speed; the report's table took 90-110 % of the base speed, so the page and the
    // column could disagree (issue 40).
    let dir = scratch("api684-range");
    let study = write_study(&dir, GRID, "");
    let text = std::fs::read_to_string(&study).unwrap();
    let without = text.replace("speed_range_rpm = [780.0, 860.0]\n", "");
    assert_ne!(without, text);
    std::fs::write(&study, without).unwrap();
    let o = gearsweep(&["run", study.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let data = dir.join("data");
    let o = gearsweep(&["report", data.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let html = std::fs::read_to_string(data.join("report/index.html")).unwrap();
    assert!(
        html.contains("API 684 torsional rule at the base speed, 820 rpm"),
        "{}",
        &html[html.find("API 684 torsional rule").unwrap_or(0)..][..120]
    );
}
