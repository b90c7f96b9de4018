//! Hostile input (issue 9, items 2, 8, 10, 12, 13, 14b): config paths resolved as the OS resolves
//! them, special files refused, every value inside a range a physical arm allows with the file and
//! key that hold it, gains that violate the existence conditions refused by everything that runs a
//! law, CLI misuse refused by name, and no colour codes in logs that are not on a terminal.
#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

mod common;

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use scara::config::{self, ConfigError, Overrides};

/// Copies the shipped configs into `dir`.
fn copy_configs(dir: &Path) {
    std::fs::create_dir_all(dir).unwrap();
    for entry in std::fs::read_dir(common::root().join("configs")).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), dir.join(entry.file_name())).unwrap();
    }
}

/// `text` as `case.toml` beside copies of the shipped configs.
fn case(text: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    copy_configs(dir.path());
    let path = dir.path().join("case.toml");
    std::fs::write(&path, text).unwrap();
    (dir, path)
}

fn load_err(text: &str) -> (ConfigError, PathBuf, tempfile::TempDir) {
    let (dir, path) = case(text);
    let err = config::load(&path, &Overrides::default())
        .err()
        .unwrap_or_else(|| panic!("must be rejected:\n{text}"));
    (err, path, dir)
}

/// Runs `cmd` for at most `limit`; `None` if it had to be killed.
fn run_for(mut cmd: Command, limit: Duration) -> Option<Output> {
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    // Drain the pipes on threads so a chatty child cannot block on a full pipe.
    let mut out = child.stdout.take().unwrap();
    let mut err = child.stderr.take().unwrap();
    let out_t = std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = out.by_ref().take(1 << 20).read_to_end(&mut v);
        v
    });
    let err_t = std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = err.read_to_end(&mut v);
        v
    });
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return Some(Output {
                status,
                stdout: out_t.join().unwrap(),
                stderr: err_t.join().unwrap(),
            });
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

// ---- item 2: `..` resolves as the OS resolves it ----

#[test]
fn a_leading_dotdot_on_the_command_line_finds_the_file() {
    let dir = tempfile::tempdir().unwrap();
    copy_configs(&dir.path().join("configs"));
    std::fs::create_dir(dir.path().join("src")).unwrap();
    let mut cmd = common::scara();
    cmd.args(["check", "../configs/fsmc.toml"])
        .current_dir(dir.path().join("src"));
    let o = run_for(cmd, Duration::from_secs(30)).expect("check ends");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("law fsmc"), "{}", stdout(&o));
}

#[test]
fn extends_with_a_leading_dotdot_reads_the_parent_directory() {
    // proj/configs holds the shipped fsmc; proj/work/configs holds a decoy of the same name with
    // another law. proj/work/run.toml extends ../configs/fsmc.toml and is checked from proj/work.
    let dir = tempfile::tempdir().unwrap();
    let proj = dir.path().join("proj");
    copy_configs(&proj.join("configs"));
    let decoy = proj.join("work/configs");
    copy_configs(&decoy);
    std::fs::write(
        decoy.join("fsmc.toml"),
        "extends = 'paper-common.toml'\n[controller]\nlaw = 'pd'\n",
    )
    .unwrap();
    std::fs::write(
        proj.join("work/run.toml"),
        "extends = '../configs/fsmc.toml'\n",
    )
    .unwrap();
    let mut cmd = common::scara();
    cmd.args(["check", "run.toml"])
        .current_dir(proj.join("work"));
    let o = run_for(cmd, Duration::from_secs(30)).expect("check ends");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("law fsmc"),
        "run.toml extends proj/configs/fsmc.toml, not the decoy: {}",
        stdout(&o)
    );
}

#[test]
fn dotdot_after_a_symlink_follows_the_link_as_the_os_does() {
    // work/link → real/deep; `link/../base.toml` is real/base.toml to the OS, not work/base.toml.
    let dir = tempfile::tempdir().unwrap();
    let real = dir.path().join("real");
    copy_configs(&real);
    std::fs::create_dir_all(real.join("deep")).unwrap();
    let work = dir.path().join("work");
    copy_configs(&work);
    std::fs::write(
        work.join("fsmc.toml"),
        "extends = 'paper-common.toml'\n[controller]\nlaw = 'pd'\n",
    )
    .unwrap();
    std::os::unix::fs::symlink(real.join("deep"), work.join("link")).unwrap();
    std::fs::write(work.join("run.toml"), "extends = 'link/../fsmc.toml'\n").unwrap();
    let loaded = config::load(&work.join("run.toml"), &Overrides::default()).unwrap();
    assert_eq!(loaded.config.controller.law, controller::Law::Fsmc);
}

// ---- item 12: messages and special files ----

#[test]
fn an_empty_file_is_blamed_not_the_flag() {
    let (_d, path) = case("");
    let err = config::load(
        &path,
        &Overrides {
            mode: Some(bus::Mode::Lockstep),
            ..Overrides::default()
        },
    )
    .unwrap_err();
    assert_eq!(err.file(), path, "{err}");
    assert!(err.to_string().contains("is required"), "{err}");
}

#[test]
fn extends_naming_a_directory_names_the_file_and_says_why() {
    let (err, path, _d) = load_err("extends = '.'\n");
    let msg = err.to_string();
    assert!(!msg.starts_with(':'), "{msg}");
    assert_eq!(err.file(), path, "{msg}");
    assert_eq!(err.key(), Some("extends"), "{msg}");
    assert!(msg.contains("not a regular file"), "{msg}");
}

#[test]
fn an_io_error_says_the_os_reason_once() {
    let o = common::run(&["check", "no/such/file.toml"]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert_eq!(err.matches("No such file or directory").count(), 1, "{err}");
    assert!(err.contains("no/such/file.toml"), "{err}");
}

#[test]
fn a_fifo_is_refused_without_blocking() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo.toml");
    let made = Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(made.success());
    let mut cmd = common::scara();
    cmd.arg("check").arg(&fifo);
    let o = run_for(cmd, Duration::from_secs(20)).expect("a FIFO must not block the loader");
    assert!(!o.status.success());
    assert!(stderr(&o).contains("not a regular file"), "{}", stderr(&o));
}

#[test]
fn a_device_is_refused_without_reading_it() {
    // Under a 1 GiB address-space limit, so that the unfixed loader fails here instead of
    // filling the machine's memory from /dev/zero.
    let mut cmd = Command::new("sh");
    cmd.arg("-c")
        .arg(format!(
            "ulimit -v 1048576; exec {} check /dev/zero",
            env!("CARGO_BIN_EXE_scara")
        ))
        .current_dir(common::root());
    let o = run_for(cmd, Duration::from_secs(20)).expect("a device must not be read");
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(
        err.contains("/dev/zero") && err.contains("not a regular file"),
        "{err}"
    );
}

#[test]
fn a_file_beyond_the_size_bound_is_refused() {
    let line = "# a comment line of a configuration file that goes on and on and on\n";
    let text = line.repeat((2 << 20) / line.len());
    let (_d, path) = case(&text);
    let err = config::load(&path, &Overrides::default()).unwrap_err();
    assert_eq!(err.file(), path);
    assert!(err.to_string().contains("larger than"), "{err}");
}

// ---- item 10: every value in a physical range, blamed on its file and key ----

#[test]
fn absurd_finite_values_are_refused_by_their_file_and_key() {
    let cases = [
        (
            "[plant.sim.non_ideal]\nnoise_q_rad = 1e300\n",
            "plant.sim.non_ideal.noise_q_rad",
        ),
        ("[plant.sim]\npayload_kg = 1e300\n", "plant.sim.payload_kg"),
        (
            "[arm]\nlink_lengths_m = [1e300, 1e300]\n",
            "arm.link_lengths_m[0]",
        ),
        (
            "[controller.axis1.fuzzy]\nk3_v = 1e300\n",
            "controller.axis1.fuzzy.k3_v",
        ),
        (
            "[plant]\ncommand_limit_v = 1e300\n",
            "plant.command_limit_v",
        ),
        ("[controller]\nu_limit_v = 1e300\n", "controller.u_limit_v"),
        ("[planner]\nduration_s = 1e300\n", "planner.duration_s"),
        (
            "[plant.sim]\nlink_masses_kg = [1e300, 8.99]\n",
            "plant.sim.link_masses_kg[0]",
        ),
        (
            "[controller.identified]\ninertia_kg_m2 = [1e300, 0.06162]\n",
            "controller.identified.inertia_kg_m2[0]",
        ),
        (
            "[monitor]\nalarm_latency_p99_us = 1e300\n",
            "monitor.alarm_latency_p99_us",
        ),
        ("[plant.sim]\nu_max_v = 1e300\n", "plant.sim.u_max_v"),
        (
            "[controller]\nhold_deceleration_rad_s2 = 1e300\n",
            "controller.hold_deceleration_rad_s2",
        ),
        (
            "[plant.sim]\ninitial_offset_rad = [0.0, 1e300]\n",
            "plant.sim.initial_offset_rad[1]",
        ),
        (
            "[plant.sim]\npayload_step = { at_s = 1e300, kg = 4.0 }\n",
            "plant.sim.payload_step.at_s",
        ),
        (
            "[plant.sim]\npayload_step = { at_s = 1.0, kg = 1e300 }\n",
            "plant.sim.payload_step.kg",
        ),
    ];
    for (body, key) in cases {
        let (err, path, _d) = load_err(&format!("extends = 'fsmc.toml'\n{body}"));
        let msg = err.to_string();
        assert_eq!(err.key(), Some(key), "{msg}");
        assert_eq!(err.file(), path, "{msg}");
        assert!(msg.contains("1e300"), "the rule shows the bad value: {msg}");
    }
}

#[test]
fn an_absurd_payload_flag_is_blamed_on_the_flag() {
    let err = config::load(
        &common::config("fsmc.toml"),
        &Overrides {
            payload_kg: Some(1e300),
            ..Overrides::default()
        },
    )
    .unwrap_err();
    assert_eq!(err.key(), Some("plant.sim.payload_kg"), "{err}");
    assert_eq!(err.file(), Path::new("--payload-kg"), "{err}");
}

#[test]
fn the_path_must_stay_inside_the_bridge_position_limits() {
    // The paper's path runs q2 near 1.71 rad; these limits end axis 2 at 1.0 rad.
    let (err, path, _d) = load_err(
        "extends = 'bridge.toml'\n[plant.bridge]\nposition_limits_rad = [[-2.6, 2.6], [0.3, 1.0]]\n",
    );
    let msg = err.to_string();
    assert_eq!(
        err.key(),
        Some("plant.bridge.position_limits_rad[1]"),
        "{msg}"
    );
    assert_eq!(err.file(), path, "{msg}");
    // `check` agrees with the loader (and so with `launch`).
    let o = common::run(&["check", path.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("plant.bridge.position_limits_rad[1]"),
        "{}",
        stderr(&o)
    );
    // A path that crosses a limit mid-move is a run the safety layer will fault (what a safety
    // test wants): valid, with a warning naming the file and the key, from `check` as from
    // `launch`. Axis 1 runs from -0.41 to -1.127 rad.
    let (_d2, crossing) = case(
        "extends = 'bridge.toml'\n[plant.bridge]\nposition_limits_rad = [[-1.0, 2.6], [0.3, 2.8]]\n",
    );
    let loaded = config::load(&crossing, &Overrides::default()).unwrap();
    assert_eq!(loaded.warnings.len(), 1, "{:?}", loaded.warnings);
    let w = &loaded.warnings[0];
    assert!(
        w.contains("plant.bridge.position_limits_rad[0]") && w.contains(crossing.to_str().unwrap()),
        "{w}"
    );
    let o = common::run(&["check", crossing.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("warning:") && stderr(&o).contains("position_limits_rad[0]"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn launch_refuses_an_absurd_duration_by_its_flag() {
    let system = common::system("dur");
    let mut cmd = common::scara();
    cmd.args([
        "launch",
        "--mode",
        "lockstep",
        "--no-monitor",
        "--duration",
        "1e300",
        "--system",
        &system,
    ]);
    let o = run_for(cmd, Duration::from_secs(60)).expect("launch ends");
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("--duration"), "{err}");
    assert!(!err.contains("controller"), "{err}");
}

// ---- item 8: the existence conditions are enforced wherever a law runs ----

const BAD_ALPHA: &str =
    "extends = 'fsmc.toml'\n[controller.axis1.sliding]\nalpha_v_per_rad = [0.621, -1.379]\n";

fn assert_names_the_violation(o: &Output, path: &Path) {
    assert!(!o.status.success(), "must refuse: {}", stdout(o));
    let err = stderr(o);
    assert!(
        err.contains("controller.axis1.sliding.alpha_v_per_rad[0]"),
        "{err}"
    );
    assert!(err.contains("Eq. 6"), "{err}");
    assert!(err.contains(path.to_str().unwrap()), "{err}");
}

#[test]
fn simulate_and_compare_refuse_gains_that_check_rejects() {
    let (_d, path) = case(BAD_ALPHA);
    let p = path.to_str().unwrap();
    let o = common::run(&["check", p]);
    assert!(!o.status.success());
    let o = common::run(&["simulate", "--config", p, "--json"]);
    assert_names_the_violation(&o, &path);
    let fsmc = common::config("fsmc.toml");
    let o = common::run(&["compare", fsmc.to_str().unwrap(), p]);
    assert_names_the_violation(&o, &path);
}

#[test]
fn launch_and_a_process_by_hand_refuse_gains_that_check_rejects() {
    let system = common::system("eq6");
    let (_d, path) = case(&format!("{BAD_ALPHA}[system]\nname = '{system}'\n"));
    let p = path.to_str().unwrap();
    let mut cmd = common::scara();
    cmd.args(["launch", p, "--mode", "lockstep", "--no-monitor"]);
    let o = run_for(cmd, Duration::from_secs(60)).expect("launch ends");
    assert_names_the_violation(&o, &path);
    // By hand, the controller alone would wait for its peers forever: it must refuse at once.
    let mut cmd = common::scara();
    cmd.args(["controller", "--config", p]);
    let o = run_for(cmd, Duration::from_secs(20)).expect("the controller refuses at once");
    assert_names_the_violation(&o, &path);
}

#[test]
fn the_experiment_opt_out_runs_and_says_so() {
    let (_d, path) = case(&format!(
        "{BAD_ALPHA}[controller]\nenforce_existence_conditions = false\n"
    ));
    let o = common::run(&["simulate", "--config", path.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(err.contains("enforce_existence_conditions"), "{err}");
    assert!(
        err.contains("controller.axis1.sliding.alpha_v_per_rad[0]") && err.contains("Eq. 6"),
        "{err}"
    );
}

// ---- item 13: CLI leftovers ----

#[test]
fn cli_misuse_is_refused_by_name() {
    let system = common::system("cli");
    let cases: [(&[&str], &str); 11] = [
        (
            &[
                "launch",
                "--cycles",
                "2",
                "--duration",
                "5",
                "--mode",
                "lockstep",
                "--no-monitor",
                "--system",
                &system,
            ],
            "--duration",
        ),
        (
            &[
                "fuzzy-surface",
                "--config",
                "configs/fsmc.toml",
                "--axis",
                "1",
                "--grid",
                "4294967296",
            ],
            "--grid",
        ),
        (&["bench", "offline", "--runs", "0"], "--runs"),
        (
            &["bench", "offline", "--max-fsmc-observer-step-ns", "nan"],
            "--max-fsmc-observer-step-ns",
        ),
        (
            &["bench", "offline", "--max-plant-alone-ratio", "nan"],
            "--max-plant-alone-ratio",
        ),
        (
            &["bench", "offline", "--max-plant-alone-ratio", "0"],
            "--max-plant-alone-ratio",
        ),
        (
            &["bench", "offline", "--min-realtime-factor", "inf"],
            "--min-realtime-factor",
        ),
        (&["reset", "--wait", "nan", "--system", &system], "--wait"),
        (&["reset", "--wait", "0", "--system", "../../x"], "--system"),
        (
            &["monitor", "--system", "../../x", "--duration", "0.1"],
            "--system",
        ),
        (
            &[
                "launch",
                "--system",
                "a/b",
                "--mode",
                "lockstep",
                "--no-monitor",
            ],
            "system",
        ),
    ];
    for (args, flag) in cases {
        let mut cmd = common::scara();
        cmd.args(args);
        let o = run_for(cmd, Duration::from_secs(30))
            .unwrap_or_else(|| panic!("scara {args:?} must be refused at once"));
        assert!(!o.status.success(), "scara {args:?} ran: {}", stdout(&o));
        assert!(stderr(&o).contains(flag), "scara {args:?}: {}", stderr(&o));
    }
}

#[test]
fn the_emulator_refuses_port_zero() {
    let port = std::net::UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let listen = format!("127.0.0.1:{port}");
    for (flag, value) in [("--peer", "127.0.0.1:0"), ("--listen", "127.0.0.1:0")] {
        let mut cmd = common::scara();
        cmd.args(["device-emulator", "--config", "configs/bridge.toml"]);
        if flag == "--peer" {
            cmd.args(["--listen", &listen]);
        }
        cmd.args([flag, value, "--duration", "0.5"]);
        let o = run_for(cmd, Duration::from_secs(30)).expect("the emulator ends");
        assert!(!o.status.success(), "{flag} {value} ran");
        assert!(stderr(&o).contains(flag), "{}", stderr(&o));
    }
}

// ---- item 14b: colour only on a terminal ----

#[test]
fn logs_written_to_a_pipe_carry_no_colour_codes() {
    let system = common::system("ansi");
    let mut cmd = common::scara();
    cmd.args([
        "launch",
        "--mode",
        "lockstep",
        "--no-monitor",
        "--system",
        &system,
    ])
    .env_remove("NO_COLOR");
    let o = run_for(cmd, Duration::from_secs(60)).expect("launch ends");
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("INFO"),
        "the launcher and its processes log: {err}"
    );
    assert!(!err.contains('\u{1b}'), "colour codes in a pipe: {err:?}");
}
