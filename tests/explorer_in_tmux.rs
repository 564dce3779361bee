//! The explorer in a real terminal: the binary runs in tmux, keys are typed
//! (pause, β_at down, dump a frame, quit) and the window resized, the screen
//! is read back, and afterwards the frame file, the logged parameter change
//! and the state of the terminal (cooked mode, echo on, main screen back) are
//! checked. A run that diverges shows its error on screen, exits 3 after `q`
//! and leaves the terminal just as sane; that one runs with `NO_COLOR=1` and
//! its screen must carry no colour escape (the first one must carry some).
//!
//! Skipped, with a message, only where tmux is not installed; `.ci/run`
//! installs it. The waits are generous polls: nothing here measures speed.

use mps::output::csv::CsvTable;
use mps::output::vtk::read_vtu;
use std::path::Path;
use std::process::{Command, Output};
use std::time::{Duration, Instant};

const WAIT: Duration = Duration::from_secs(90);

/// A tmux server of our own (its own socket), killed on drop.
struct Tmux {
    socket: String,
}

impl Tmux {
    fn cmd(&self, args: &[&str]) -> Output {
        Command::new("tmux")
            .args(["-L", &self.socket, "-f", "/dev/null"])
            .args(args)
            .env("TERM", "xterm-256color")
            .env_remove("NO_COLOR")
            .env_remove("TMUX")
            .output()
            .expect("tmux runs")
    }

    fn screen(&self) -> String {
        let out = self.cmd(&["capture-pane", "-p", "-t", "e2e"]);
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    /// The screen with its colour and attribute escape sequences.
    fn styled_screen(&self) -> String {
        let out = self.cmd(&["capture-pane", "-p", "-e", "-t", "e2e"]);
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    fn keys(&self, keys: &[&str]) {
        let mut args = vec!["send-keys", "-t", "e2e"];
        args.extend(keys);
        assert!(self.cmd(&args).status.success());
    }

    /// Polls the screen until `accept` holds; panics with the screen if it never does.
    fn wait_for(&self, what: &str, accept: impl Fn(&str) -> bool) -> String {
        let deadline = Instant::now() + WAIT;
        loop {
            let screen = self.screen();
            if accept(&screen) {
                return screen;
            }
            if Instant::now() > deadline {
                panic!("the screen never showed {what}; last screen:\n{screen}");
            }
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = self.cmd(&["kill-server"]);
    }
}

/// Whether SGR escape sequences on `screen` set a foreground or background
/// colour (30–38, 40–48, 90–97, 100–107); attributes alone do not count.
fn uses_colour(screen: &str) -> bool {
    screen.split("\x1b[").skip(1).any(|rest| {
        let Some(end) = rest.find('m') else {
            return false;
        };
        rest[..end].split(';').any(|p| {
            matches!(
                p.parse::<u32>(),
                Ok(30..=38 | 40..=48 | 90..=97 | 100..=107)
            )
        })
    })
}

fn tmux_present() -> bool {
    Command::new("tmux")
        .arg("-V")
        .output()
        .is_ok_and(|o| o.status.success())
}

/// Starts a shell in a fresh tmux server at 100 × 30 and types the explorer's
/// command line for `case` writing into `out`. After the explorer exits, the
/// shell prints its exit code and whether the terminal is back in cooked mode
/// with echo; the markers are computed by the shell, so the typed command
/// line itself never matches them.
fn start_explorer(case: &Path, out: &Path, env: &str) -> Tmux {
    let tmux = Tmux {
        socket: format!(
            "mps-e2e-{}-{}",
            std::process::id(),
            out.file_name().unwrap().to_string_lossy()
        ),
    };
    let started = tmux.cmd(&[
        "new-session",
        "-d",
        "-s",
        "e2e",
        "-x",
        "100",
        "-y",
        "30",
        "env PS1='$ ' sh",
    ]);
    assert!(started.status.success(), "{started:?}");
    let line = format!(
        "{env} {} {} --out {} --threads 1; echo mps-exit=$?:; \
         stty -a | tr -s ' ;' '\\n\\n' | grep -x -e icanon -e -icanon -e echo -e -echo | tr '\\n' ' '; \
         echo stty-$((6 * 7))",
        env!("CARGO_BIN_EXE_mps"),
        case.display(),
        out.display()
    );
    tmux.keys(&["-l", &line]);
    tmux.keys(&["Enter"]);
    tmux
}

/// Quits with `q` and checks the exit code and that the terminal is sane.
fn quit_and_check(tmux: &Tmux, exit_code: i32) -> String {
    tmux.keys(&["q"]);
    after_exit(tmux, exit_code)
}

/// Waits for the explorer to have ended, checks its exit code and that the
/// terminal is sane again; returns the screen.
fn after_exit(tmux: &Tmux, exit_code: i32) -> String {
    let after = tmux.wait_for("the shell after the explorer", |s| s.contains("stty-42"));
    assert!(after.contains(&format!("mps-exit={exit_code}:")), "{after}");
    assert!(
        after.contains("icanon echo stty-42"),
        "cooked mode and echo: {after}"
    );
    assert!(
        !after.contains("coupling"),
        "the alternate screen is left: {after}"
    );
    after
}

#[test]
fn pause_tune_dump_and_quit_in_a_real_terminal() {
    if !tmux_present() {
        println!("SKIPPED: tmux is not installed (.ci/run installs it)");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/still_water.toml");
    let tmux = start_explorer(&case, &out, "");

    tmux.wait_for("a running solver", |s| {
        s.contains("state    running") && s.contains("still water")
    });
    assert!(uses_colour(&tmux.styled_screen()), "colours by default");
    tmux.keys(&["Space"]);
    let paused = tmux.wait_for("the paused state", |s| s.contains("state    paused"));
    assert!(paused.contains("β_at     0.85"), "{paused}");
    // Down to 80 × 24: the layout follows the new size.
    assert!(
        tmux.cmd(&["resize-window", "-t", "e2e", "-x", "80", "-y", "24"])
            .status
            .success()
    );
    tmux.wait_for("the layout at 80 columns", |s| {
        s.lines()
            .next()
            .is_some_and(|l| l.chars().count() == 80 && l.ends_with('┐'))
            && s.contains("state    paused")
    });
    tmux.keys(&["b"]);
    tmux.wait_for("β_at lowered", |s| s.contains("β_at     0.84"));
    tmux.keys(&["w"]);
    tmux.wait_for("the checkpoint message", |s| s.contains("checkpoint at"));
    tmux.keys(&["v"]);
    let dumped = tmux.wait_for("the dump message", |s| s.contains("wrote "));
    println!("the explorer at 80 × 24:\n{dumped}");
    quit_and_check(&tmux, 0);

    let frames: Vec<String> = std::fs::read_dir(out.join("frames"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(frames.len(), 1, "{frames:?}");
    let saved = mps::checkpoint::load(&out.join("checkpoint")).expect("the checkpoint loads");
    assert_eq!(
        saved.solver.two_phase.beta_at, 0.84,
        "the tuned beta_at is saved"
    );
    let step: f64 = frames[0]
        .trim_start_matches("dump_")
        .trim_end_matches(".vtu")
        .parse()
        .unwrap();
    let frame = read_vtu(&out.join("frames").join(&frames[0])).unwrap();
    assert!(
        frame.positions.len() > 1800,
        "every particle is in the frame"
    );
    assert!(dumped.contains(&frames[0]), "the screen names the file");
    assert!(
        dumped.contains(&format!("step     {step} ")),
        "the panel shows the dumped step {step}: {dumped}"
    );

    let csv = CsvTable::load(&out.join("diagnostics.csv")).unwrap();
    let col = |name: &str| csv.columns().iter().position(|c| c == name).unwrap();
    let changed = (0..csv.rows())
        .map(|i| csv.row(i))
        .find(|r| r[col("beta_at")] == 0.84)
        .expect("the change of beta_at is logged");
    assert_eq!(
        changed[col("step")],
        step,
        "logged at the paused step, where the dump was taken too"
    );
}

#[test]
fn a_failing_run_shows_its_error_and_still_restores_the_terminal() {
    if !tmux_present() {
        println!("SKIPPED: tmux is not installed (.ci/run installs it)");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    // A block of water with no walls falls out of its domain.
    let case = dir.path().join("falling.toml");
    std::fs::write(
        &case,
        "[domain]\nmin = [0.0, 0.0]\nmax = [0.1, 0.1]\n[particles]\nspacing = 0.01\n\
         [[fluid]]\nshape = \"rectangle\"\nmin = [0.02, 0.02]\nmax = [0.08, 0.08]\n\
         [output]\nend_time = 1.0\n",
    )
    .unwrap();
    let out = dir.path().join("failing");
    let tmux = start_explorer(&case, &out, "NO_COLOR=1");
    let failed = tmux.wait_for("the failure", |s| s.contains("the run failed"));
    let styled = tmux.styled_screen();
    assert!(
        !uses_colour(&styled),
        "NO_COLOR: no colour at all: {styled:?}"
    );
    assert!(styled.contains('\x1b'), "attributes still mark the state");
    assert!(failed.contains("left the domain"), "{failed}");
    assert!(failed.contains("FAILED"), "{failed}");
    let after = quit_and_check(&tmux, 3);
    assert!(after.contains("mps: error: the run failed"), "{after}");
    assert!(
        out.join("frames/diverged.vtu").exists(),
        "the last state is kept"
    );
}

/// The process whose parent is `parent`, from `/proc` (the explorer under
/// the pane's shell).
fn child_of(parent: u32) -> Option<u32> {
    std::fs::read_dir("/proc").ok()?.find_map(|entry| {
        let pid: u32 = entry.ok()?.file_name().to_str()?.parse().ok()?;
        let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
        // `pid (name) state ppid ...`; the name may hold spaces.
        let ppid: u32 = stat
            .rsplit_once(')')?
            .1
            .split_whitespace()
            .nth(1)?
            .parse()
            .ok()?;
        (ppid == parent).then_some(pid)
    })
}

#[test]
fn a_signal_saves_a_checkpoint_and_restores_the_terminal() {
    if !tmux_present() {
        println!("SKIPPED: tmux is not installed (.ci/run installs it)");
        return;
    }
    // What a dropped SSH session sends: the run must not be lost, nor the
    // terminal left raw (it was, with nothing saved, and the process killed).
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("signalled");
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/still_water.toml");
    let tmux = start_explorer(&case, &out, "");
    tmux.wait_for("a running solver", |s| {
        s.contains("state    running") && s.contains("still water")
    });
    let shell = tmux.cmd(&["display-message", "-p", "-t", "e2e", "#{pane_pid}"]);
    let shell: u32 = String::from_utf8_lossy(&shell.stdout)
        .trim()
        .parse()
        .unwrap();
    let explorer = child_of(shell).expect("the explorer under the pane's shell");
    let killed = Command::new("kill")
        .args(["-TERM", &explorer.to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let after = after_exit(&tmux, 4);
    assert!(
        after.contains("mps: interrupted; checkpoint at t ="),
        "{after}"
    );
    let saved = mps::checkpoint::load(&out.join("checkpoint")).expect("the checkpoint loads");
    assert!(
        saved.solver.step > 0,
        "saved where it was, not at the start"
    );
}
