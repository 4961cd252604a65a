//! `odocab scenario --shard I/N --out FILE` and `odocab merge`: the shards of a
//! campaign, merged, print the report one run prints, bit for bit, for every N from 1
//! to the number of runs; shards that do not make one campaign are refused in one line.

mod common;

use common::{fails_with_one_line, odocab};
use std::path::{Path, PathBuf};

/// A mismatch campaign of 2 cells × 1 scenario × 2 runs: 4 runs, and the lab's
/// calibration skipped (`nominal`) to keep it short.
fn campaign(dir: &Path) -> Vec<String> {
    let grid = dir.join("grid.toml");
    std::fs::write(
        &grid,
        "[[cell]]\nname = \"as calibrated\"\n\n[[cell]]\nname = \"gyro noise x2\"\nsim.gyro.noise_deg_s = 0.4\n",
    )
    .expect("written");
    [
        "scenario",
        "figure8",
        "--runs",
        "2",
        "--seed",
        "7",
        "--calibration",
        "nominal",
        "--mismatch",
        grid.to_str().expect("utf-8"),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

fn stdout(args: &[String]) -> Vec<u8> {
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = odocab(&args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

fn shards(dir: &Path, base: &[String], n: usize) -> Vec<PathBuf> {
    let seed = &base[5];
    (0..n)
        .map(|i| {
            let out = dir.join(format!("seed-{seed}-shard-{i}-of-{n}.json"));
            let mut args = base.to_vec();
            args.extend([
                "--shard".to_string(),
                format!("{i}/{n}"),
                "--out".to_string(),
                out.to_string_lossy().into_owned(),
            ]);
            let said = String::from_utf8(stdout(&args)).expect("utf-8");
            assert!(said.starts_with(&format!("shard {i}/{n}: ")), "{said}");
            out
        })
        .collect()
}

fn merge(files: &[PathBuf], json: bool) -> Vec<u8> {
    let mut args = vec!["merge".to_string()];
    args.extend(files.iter().map(|f| f.to_string_lossy().into_owned()));
    if json {
        args.push("--json".into());
    }
    stdout(&args)
}

#[test]
fn shards_merged_print_the_single_runs_report_bit_for_bit() {
    let dir = std::env::temp_dir().join(format!("odocab-shards-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let base = campaign(&dir);
    let table = stdout(&base);
    let mut with_json = base.clone();
    with_json.push("--json".into());
    let json = stdout(&with_json);
    assert!(String::from_utf8_lossy(&table).contains("gyro noise x2"));
    for n in 1..=4 {
        let files = shards(&dir, &base, n);
        assert_eq!(merge(&files, false), table, "N = {n}, table");
        assert_eq!(merge(&files, true), json, "N = {n}, JSON");
        // The order the files are given in does not matter.
        let reversed: Vec<PathBuf> = files.iter().rev().cloned().collect();
        assert_eq!(merge(&reversed, true), json, "N = {n}, reversed");
    }
    let files = shards(&dir, &base, 3);
    let path = |f: &PathBuf| f.to_string_lossy().into_owned();
    fails_with_one_line(
        &["merge", &path(&files[0]), &path(&files[2])],
        "shard 1/3 missing",
    );
    fails_with_one_line(
        &[
            "merge",
            &path(&files[0]),
            &path(&files[0]),
            &path(&files[1]),
        ],
        "both shard 0/3",
    );
    // A shard of another campaign (other seeds) is refused.
    let mut other = base.clone();
    other[5] = "8".into();
    let foreign = shards(&dir, &other, 3);
    fails_with_one_line(
        &[
            "merge",
            &path(&files[0]),
            &path(&files[1]),
            &path(&foreign[2]),
        ],
        "not shards of one campaign",
    );
    let text = dir.join("not-a-shard.json");
    std::fs::write(&text, "{\"hello\": 1}").expect("written");
    fails_with_one_line(&["merge", &path(&text)], "not a shard file");
    fails_with_one_line(&["merge", "/nonexistent/shard.json"], "cannot read");
    fails_with_one_line(
        &["scenario", "figure8", "--shard", "4/4", "--out", "x.json"],
        "0 <= I < N",
    );
    fails_with_one_line(&["scenario", "figure8", "--shard", "0/4"], "--out");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Without a grid, and with the lab's calibration (its figures carried through the
/// shard files): two shards of circles50 merge into the single run's table and JSON.
#[test]
fn a_plain_campaign_with_the_lab_calibration_merges_too() {
    let dir = std::env::temp_dir().join(format!("odocab-shards-plain-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let base: Vec<String> = ["scenario", "circles50", "--runs", "2", "--seed", "3"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let mut with_json = base.clone();
    with_json.push("--json".into());
    let files = shards(&dir, &base, 2);
    assert_eq!(merge(&files, true), stdout(&with_json));
    let table = merge(&files, false);
    assert!(String::from_utf8_lossy(&table).contains("rate table and static recording"));
    let _ = std::fs::remove_dir_all(&dir);
}
