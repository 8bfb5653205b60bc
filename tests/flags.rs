//! The binary checks every flag once, before the library runs (`coordinator/cli/src/commands`):
//! a value that does not fit is bad input (exit 2, `error: --flag: …`) and nothing is solved
//! or written.

use crate::common::*;

#[test]
fn unusable_flag_values_are_bad_input_before_anything_runs() {
    let t = tempfile::tempdir().expect("tmp");
    let out = t.path().join("out");
    let out_s = out.to_str().expect("utf-8");
    let cases: [(&[&str], &str); 7] = [
        (
            &["run", "--workers", "0"],
            "error: --workers: expected at least 1",
        ),
        (
            &["run", "--job-timeout", "0"],
            "error: --job-timeout: expected a positive",
        ),
        (
            &["run", "--cache", "nats"],
            "error: --cache nats needs --nats URL",
        ),
        (&["run", "--forms", "tube,bogus"], "error: --forms: "),
        (
            &[
                "run",
                "--nats",
                "nats://127.0.0.1:1",
                "--nats-namespace",
                "a.b",
            ],
            "a.b",
        ),
        (
            &["agent", "--nats", "nats://127.0.0.1:1", "--ack-wait", "0"],
            "error: --ack-wait: expected a positive",
        ),
        (
            &[
                "agent",
                "--nats",
                "nats://127.0.0.1:1",
                "--max-deliver",
                "0",
            ],
            "error: --max-deliver: expected at least 1",
        ),
    ];
    for (args, expected) in cases {
        let mut a: Vec<&str> = args.to_vec();
        if a[0] == "run" {
            a.extend(["--out", out_s]);
        }
        let o = smallgain(&a);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(expected), "{a:?}: {}", stderr(&o));
        assert!(!out.exists(), "{a:?}: nothing is written");
    }
    let o = smallgain(&["simulate", "no/report.json", "--runs", "0"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("error: --runs: expected a positive number of runs, found 0"));
}
