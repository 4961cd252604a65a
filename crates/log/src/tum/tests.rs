use super::*;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};

/// A fresh file path under the system's temporary folder (the folder removed on drop).
struct Scratch(PathBuf);

impl Scratch {
    fn new() -> Scratch {
        static NEXT: AtomicU64 = AtomicU64::new(0);
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("odocab-tum-{}-{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temporary folder");
        Scratch(dir)
    }

    fn path(&self) -> PathBuf {
        self.0.join("traj.txt")
    }

    fn write(&self, text: &str) -> PathBuf {
        let p = self.path();
        std::fs::write(&p, text).expect("write test file");
        p
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Awkward numbers (thirds, tiny, huge, negative zero) and a heading that turns three
/// times, 0.7 rad per sample.
fn poses() -> Vec<(f64, Pose2)> {
    (0..40)
        .map(|i| {
            let k = f64::from(i);
            let x = [k / 3.0, -0.0, 1e-300, 6.02e23][i as usize % 4];
            (
                1.7e9 + 0.1 * k,
                Pose2 {
                    x,
                    y: -k * 0.1 - 1.0 / 7.0,
                    theta: 0.7 * k - 2.0,
                },
            )
        })
        .collect()
}

#[test]
fn round_trip_is_exact() {
    let dir = Scratch::new();
    let written = poses();
    write_tum(&dir.path(), &written).expect("written");
    let read = read_tum(&dir.path()).expect("read");
    assert_eq!(read.len(), written.len());
    for ((t0, p0), (t1, p1)) in written.iter().zip(&read) {
        assert_eq!(t0.to_bits(), t1.to_bits());
        assert_eq!(p0.x.to_bits(), p1.x.to_bits());
        assert_eq!(p0.y.to_bits(), p1.y.to_bits());
        // The heading comes back through atan2, unwrapped: a few ulps off, no 2π jumps.
        assert!(
            (p0.theta - p1.theta).abs() < 1e-14,
            "{} vs {}",
            p0.theta,
            p1.theta
        );
    }
}

#[test]
fn lines_are_what_evo_reads() {
    let dir = Scratch::new();
    let theta = 2.5_f64;
    write_tum(
        &dir.path(),
        &[(
            0.1,
            Pose2 {
                x: 1.0 / 3.0,
                y: 2.0,
                theta,
            },
        )],
    )
    .expect("written");
    let text = std::fs::read_to_string(dir.path()).expect("read back");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 2);
    assert!(lines[0].starts_with('#'));
    // Single spaces, no trailing one: evo splits on exactly one space.
    let fields: Vec<&str> = lines[1].split(' ').collect();
    assert_eq!(fields.len(), 8, "{}", lines[1]);
    let v: Vec<f64> = fields.iter().map(|f| f.parse().expect("number")).collect();
    let q = yaw_quaternion(theta);
    assert_eq!(v, [0.1, 1.0 / 3.0, 2.0, 0.0, q.x, q.y, q.z, q.w]);
}

#[test]
fn reads_foreign_spacing_comments_and_the_negated_quaternion() {
    let dir = Scratch::new();
    let p = dir.write(concat!(
        "# from elsewhere\n\n",
        "0.0\t1 2 0.0  0 0 0 -1\n",
        "0.5 1 2 0 0 0 0.8 0.6\n",
        "  # note\n",
        "1.0 1 2 0 0 0 1 0\n",
        "1.5 1 2 0 0 0 0.8 -0.6\n",
        "2.0 1 2 0 0 0 0 1\n",
    ));
    let read = read_tum(&p).expect("read");
    let thetas: Vec<f64> = read.iter().map(|(_, p)| p.theta).collect();
    // (0, 0, 0, -1) is the identity: θ = 0, not 2π; then the heading turns on through π
    // to 2π, unwrapped.
    assert_eq!(thetas.len(), 5);
    assert_eq!(thetas[0], 0.0);
    assert!((thetas[2] - PI).abs() < 1e-15, "{thetas:?}");
    assert!((thetas[4] - TAU).abs() < 1e-15, "{thetas:?}");
}

fn refused(text: &str) -> String {
    let dir = Scratch::new();
    let p = dir.write(text);
    match read_tum(&p) {
        Ok(poses) => panic!("accepted {text:?}: {poses:?}"),
        Err(e) => {
            let message = e.to_string();
            assert!(!message.contains('\n'), "one line: {message}");
            message
        }
    }
}

#[test]
fn bad_files_are_refused_with_the_line() {
    let cases = [
        ("0 0 0 0 0 0 1\n", ":1: 7 column(s): expected 8"),
        ("0 0 0 0 0 0 0 1 9\n", ":1: 9 column(s)"),
        ("0,0,0,0,0,0,0,1\n", ":1: 1 column(s)"),
        (
            "0 0 abc 0 0 0 0 1\n",
            ":1: ty: expected a finite number, found `abc`",
        ),
        (
            "0 NaN 0 0 0 0 0 1\n",
            ":1: tx: expected a finite number, found `NaN`",
        ),
        ("0 0 0 0 0 0 0 inf\n", ":1: qw: expected a finite number"),
        (
            "1 0 0 0 0 0 0 1\n# c\n1 0 0 0 0 0 0 1\n",
            ":3: timestamp goes backwards or repeats: 1 after 1",
        ),
        (
            "2 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n",
            ":2: timestamp goes backwards",
        ),
        (
            "0 0 0 0 0 0 0 0.9\n",
            ":1: the quaternion (0, 0, 0, 0.9) has norm 0.9, not 1",
        ),
        (
            "0 0 0 0 0.6 0 0 0.8\n",
            ":1: the quaternion (0.6, 0, 0, 0.8) is not a rotation about z",
        ),
        ("0 0 0 0 0 0.6 0 0.8\n", "is not a rotation about z"),
        ("0 0 0 0.5 0 0 0 1\n", ":1: tz = 0.5 m"),
    ];
    for (text, expected) in cases {
        let message = refused(text);
        assert!(message.contains(expected), "{text:?}: {message}");
        assert!(message.contains("traj.txt"), "{message}");
    }
    assert!(refused("# only a comment\n\n").contains("no poses"));
}

#[test]
fn a_missing_file_is_an_io_error() {
    let dir = Scratch::new();
    assert!(matches!(read_tum(&dir.path()), Err(LogError::Io { .. })));
}

#[test]
fn a_full_disk_is_an_error_not_a_panic() {
    let full = Path::new("/dev/full");
    if !full.exists() {
        return; // not Linux
    }
    match write_tum(full, &poses()) {
        Err(LogError::Io { path, source }) => {
            assert_eq!(path, full);
            assert_eq!(source.raw_os_error(), Some(28), "ENOSPC: {source}");
        }
        other => panic!("expected an I/O error, got {other:?}"),
    }
}

#[test]
fn the_writer_refuses_what_evo_would_and_writes_nothing() {
    let dir = Scratch::new();
    let p = Pose2 {
        x: 0.0,
        y: 0.0,
        theta: 0.0,
    };
    let nan = Pose2 { x: f64::NAN, ..p };
    let cases = [
        (vec![(0.0, p), (0.1, nan)], "pose 1: not finite"),
        (vec![(f64::INFINITY, p)], "pose 0: not finite"),
        (
            vec![(0.0, p), (0.1, p), (0.1, p)],
            "pose 2: time 0.1 s after 0.1 s",
        ),
    ];
    for (poses, expected) in cases {
        let message = write_tum(&dir.path(), &poses)
            .expect_err("refused")
            .to_string();
        assert!(message.contains(expected), "{message}");
        assert!(!dir.path().exists(), "nothing written");
    }
}
