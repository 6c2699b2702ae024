//! The one way the tests start processes: the `paracord` binary (and the
//! browser of `tests/fleet/replay_browser.rs`), alone or as a fleet of daemons.
//!
//! - [`TestCommand`] runs a program to its end under a deadline (a watchdog
//!   against hangs, never a performance assertion): on expiry it kills the
//!   child's whole process group and fails the test naming the command, with
//!   what it printed so far. [`Output`] holds what it printed and asserts on
//!   its exit with everything printed shown on failure.
//! - [`Daemon`] is a started process that is killed (with its process group)
//!   and reaped when dropped, logs stdout and stderr to a file, prints that
//!   log when the test fails, and is killed by its own watchdog after its
//!   deadline.
//! - [`TestDir`] is a fresh private directory per test, removed when the
//!   test passes and kept (and named) when it fails.
//! - [`one_fleet_at_a_time`] serialises every test that starts a fleet (a
//!   process mutex and a lock file under cargo's target tmpdir, so fleets of
//!   concurrent test processes wait for each other too: two cores, and
//!   timing is what the executive is about); only its guard hands out fleet
//!   names ([`FleetLock::fleet_name`]), unique per test, process and call, so
//!   no two tests share an iceoryx2 service. When the guard is released it
//!   checks that nothing of those fleets is left under the iceoryx2 root
//!   (see [`FleetLock`]'s `Drop`): after every fleet test, not once after
//!   the suite, so the check is deterministic however tests are ordered or
//!   run in parallel (no other test fleet runs while the lock is held).
//!
//! Every child leads its own process group, so killing the group also stops
//! what it started (a `paracord demo`'s fleet, chromium's helpers).
//!
//! Each test module uses it as `use crate::support::harness;` (tests/support/mod.rs).

#![allow(dead_code)]

pub use super::json;

use std::collections::BTreeSet;
use std::ffi::{OsStr, OsString};
use std::fs::{self, File, OpenOptions};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{mpsc, Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// The binary under test.
pub const BIN: &str = env!("CARGO_BIN_EXE_paracord");

/// Deadline of a [`TestCommand`] that sets none.
pub const DEFAULT_DEADLINE: Duration = Duration::from_secs(300);

/// Lines of a log shown when a test fails.
const LOG_TAIL: usize = 40;

/// The crate root (`scenarios/`, `tests/data/` are below it).
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A number no other call in this process gets.
fn unique() -> usize {
    static NEXT: AtomicUsize = AtomicUsize::new(0);
    NEXT.fetch_add(1, Ordering::Relaxed)
}

/// The last `n` lines of `text`.
fn tail(text: &str, n: usize) -> String {
    let lines: Vec<&str> = text.lines().collect();
    lines[lines.len().saturating_sub(n)..].join("\n")
}

/// Sends `signal` (a name such as `KILL`) to the process group led by `pid`.
pub fn kill_group(pid: u32, signal: &str) {
    let _ = Command::new("kill")
        .args([format!("-{signal}"), "--".into(), format!("-{pid}")])
        .stderr(Stdio::null())
        .status();
}

/// Sends `signal` to the process `pid` alone; whether `kill` succeeded.
pub fn signal(pid: u32, signal: &str) -> bool {
    Command::new("kill")
        .args([format!("-{signal}"), pid.to_string()])
        .status()
        .is_ok_and(|s| s.success())
}

// ---------------------------------------------------------------------------
// Scratch directories
// ---------------------------------------------------------------------------

/// A fresh, private directory for one test: `$TMPDIR/paracord-TESTFILE-NAME-PID-N`.
/// Removed on drop when the test passes; kept, and its path printed, when it fails.
pub struct TestDir {
    path: PathBuf,
}

impl TestDir {
    pub fn new(name: &str) -> TestDir {
        TestDir::at(std::env::temp_dir().join(format!(
            "paracord-{}-{name}-{}-{}",
            env!("CARGO_CRATE_NAME"),
            std::process::id(),
            unique()
        )))
    }

    /// The directory `path`, emptied (for a directory whose name is given,
    /// such as the one `paracord demo` logs a fleet to: `$TMPDIR/paracord-FLEET`).
    pub fn at(path: PathBuf) -> TestDir {
        let _ = fs::remove_dir_all(&path);
        fs::create_dir_all(&path).unwrap_or_else(|e| panic!("cannot create {}: {e}", path.display()));
        TestDir { path }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// `self/rel` as a string, for command lines.
    pub fn arg(&self, rel: &str) -> String {
        self.path.join(rel).to_str().expect("utf-8 path").to_string()
    }
}

impl std::ops::Deref for TestDir {
    type Target = Path;

    fn deref(&self) -> &Path {
        &self.path
    }
}

impl AsRef<Path> for TestDir {
    fn as_ref(&self) -> &Path {
        &self.path
    }
}

impl Drop for TestDir {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("kept {} for inspection", self.path.display());
        } else {
            let _ = fs::remove_dir_all(&self.path);
        }
    }
}

/// The last lines of every `*.log` file in `dir` but those in `skip`, each
/// under a line naming it.
pub fn log_tails(dir: &Path, skip: &[&Path]) -> String {
    let mut files: Vec<PathBuf> = fs::read_dir(dir)
        .map(|d| d.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    files.retain(|p| p.extension().is_some_and(|e| e == "log") && !skip.contains(&p.as_path()));
    files.sort();
    let mut s = String::new();
    for f in files {
        let text = String::from_utf8_lossy(&fs::read(&f).unwrap_or_default()).into_owned();
        s += &format!("--- {} ---\n{}\n", f.display(), tail(&text, LOG_TAIL));
    }
    s
}

// ---------------------------------------------------------------------------
// Commands run to their end
// ---------------------------------------------------------------------------

/// A program to run with arguments, working directory, environment and a deadline.
#[derive(Clone, Debug)]
pub struct TestCommand {
    program: PathBuf,
    args: Vec<OsString>,
    cwd: Option<PathBuf>,
    envs: Vec<(OsString, OsString)>,
    deadline: Duration,
    capture: Option<(PathBuf, String)>,
}

impl TestCommand {
    /// `program` with no arguments, in the test's working directory, under [`DEFAULT_DEADLINE`].
    pub fn new(program: impl AsRef<OsStr>) -> TestCommand {
        TestCommand {
            program: PathBuf::from(program.as_ref()),
            args: Vec::new(),
            cwd: None,
            envs: Vec::new(),
            deadline: DEFAULT_DEADLINE,
            capture: None,
        }
    }

    /// The binary under test.
    pub fn paracord() -> TestCommand {
        TestCommand::new(BIN)
    }

    pub fn arg(mut self, arg: impl AsRef<OsStr>) -> TestCommand {
        self.args.push(arg.as_ref().to_owned());
        self
    }

    pub fn args<I, S>(mut self, args: I) -> TestCommand
    where
        I: IntoIterator<Item = S>,
        S: AsRef<OsStr>,
    {
        self.args.extend(args.into_iter().map(|a| a.as_ref().to_owned()));
        self
    }

    pub fn current_dir(mut self, dir: impl AsRef<Path>) -> TestCommand {
        self.cwd = Some(dir.as_ref().to_path_buf());
        self
    }

    pub fn env(mut self, key: impl AsRef<OsStr>, value: impl AsRef<OsStr>) -> TestCommand {
        self.envs
            .push((key.as_ref().to_owned(), value.as_ref().to_owned()));
        self
    }

    /// How long [`run`](Self::run) waits before it kills the command and
    /// fails; how long a [`Daemon`] may run before its watchdog kills it.
    pub fn deadline(mut self, deadline: Duration) -> TestCommand {
        self.deadline = deadline;
        self
    }

    /// [`run`](Self::run) leaves stdout in `dir/STEM.stdout` and stderr in
    /// `dir/STEM.log` (by default both go to temporary files it removes).
    pub fn capture_to(mut self, dir: &Path, stem: &str) -> TestCommand {
        self.capture = Some((dir.to_path_buf(), stem.to_string()));
        self
    }

    /// The arguments, as given.
    pub fn get_args(&self) -> &[OsString] {
        &self.args
    }

    /// `NAME ARGS` as one line, `NAME` the program's file name.
    pub fn line(&self) -> String {
        let name = self
            .program
            .file_name()
            .unwrap_or(self.program.as_os_str())
            .to_string_lossy()
            .into_owned();
        let mut words = vec![name];
        words.extend(self.args.iter().map(|a| a.to_string_lossy().into_owned()));
        words.join(" ")
    }

    fn command(&self, stdout: File, stderr: File) -> Command {
        let mut cmd = Command::new(&self.program);
        cmd.args(&self.args)
            .stdin(Stdio::null())
            .stdout(stdout)
            .stderr(stderr)
            .process_group(0);
        if let Some(dir) = &self.cwd {
            cmd.current_dir(dir);
        }
        for (k, v) in &self.envs {
            cmd.env(k, v);
        }
        cmd
    }

    /// Runs the command to its end. Its output goes to files (read when it
    /// exits), so whatever it leaves running cannot hold the test up. After
    /// the deadline its process group is killed and the test fails with the
    /// command line and what it printed so far.
    pub fn run(self) -> Output {
        let (out_path, err_path, keep) = match &self.capture {
            Some((dir, stem)) => (
                dir.join(format!("{stem}.stdout")),
                dir.join(format!("{stem}.log")),
                true,
            ),
            None => {
                let base = format!(
                    "paracord-{}-{}-run{}",
                    env!("CARGO_CRATE_NAME"),
                    std::process::id(),
                    unique()
                );
                let dir = std::env::temp_dir();
                (
                    dir.join(format!("{base}.stdout")),
                    dir.join(format!("{base}.stderr")),
                    false,
                )
            }
        };
        let create =
            |p: &Path| File::create(p).unwrap_or_else(|e| panic!("cannot create {}: {e}", p.display()));
        let line = self.line();
        let mut child = self
            .command(create(&out_path), create(&err_path))
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start `{line}`: {e}"));
        let read = || {
            let read = |p: &Path| String::from_utf8_lossy(&fs::read(p).unwrap_or_default()).into_owned();
            let (stdout, stderr) = (read(&out_path), read(&err_path));
            if !keep {
                let _ = fs::remove_file(&out_path);
                let _ = fs::remove_file(&err_path);
            }
            (stdout, stderr)
        };
        let started = Instant::now();
        let status = loop {
            match child.try_wait() {
                Ok(Some(status)) => break status,
                Ok(None) if started.elapsed() < self.deadline => {
                    std::thread::sleep(Duration::from_millis(10))
                }
                Ok(None) => {
                    kill_group(child.id(), "KILL");
                    let _ = child.kill();
                    let _ = child.wait();
                    let (stdout, stderr) = read();
                    panic!(
                        "watchdog: `{line}` still running after {:?}; killed\n--- stderr so far ---\n{stderr}\
                         --- stdout so far ---\n{stdout}",
                        self.deadline
                    );
                }
                Err(e) => {
                    kill_group(child.id(), "KILL");
                    panic!("cannot wait for `{line}`: {e}");
                }
            }
        };
        let (stdout, stderr) = read();
        Output {
            command: line,
            status,
            stdout,
            stderr,
        }
    }

    /// Starts the command as a daemon named `role`: stdout and stderr are
    /// appended to `log`, stdin is empty.
    pub fn spawn(self, role: &str, log: &Path) -> Daemon {
        Daemon::start(self, role, log)
    }
}

/// `paracord ARGS` in `cwd`, run to its end under [`DEFAULT_DEADLINE`].
pub fn paracord_in(cwd: &Path, args: &[&str]) -> Output {
    TestCommand::paracord().args(args).current_dir(cwd).run()
}

/// `paracord ARGS` in the crate root, run to its end under [`DEFAULT_DEADLINE`].
pub fn paracord(args: &[&str]) -> Output {
    paracord_in(root(), args)
}

/// `paracord ARGS` in the crate root, which must exit 0; its stdout.
pub fn paracord_ok(args: &[&str]) -> String {
    paracord(args).assert_success().stdout.clone()
}

/// `paracord solve INPUT --json EXTRA` in the crate root, which must exit 0
/// and print JSON.
pub fn solve_json(input: &str, extra: &[&str]) -> serde_json::Value {
    let mut args = vec!["solve", input, "--json"];
    args.extend_from_slice(extra);
    paracord(&args).assert_success().stdout_json()
}

/// What a finished command did.
#[derive(Debug)]
pub struct Output {
    /// The command line, as [`TestCommand::line`] writes it.
    pub command: String,
    pub status: ExitStatus,
    pub stdout: String,
    pub stderr: String,
}

impl Output {
    /// The exit code; `None` when a signal ended the process.
    pub fn code(&self) -> Option<i32> {
        self.status.code()
    }

    pub fn success(&self) -> bool {
        self.status.success()
    }

    /// The command, its exit and everything it printed.
    pub fn describe(&self) -> String {
        format!(
            "`{}` exited with {}\n--- stderr ---\n{}--- stdout ---\n{}",
            self.command, self.status, self.stderr, self.stdout
        )
    }

    /// Fails unless the command exited 0.
    pub fn assert_success(&self) -> &Output {
        assert!(self.success(), "command failed:\n{}", self.describe());
        self
    }

    /// Fails unless the command exited with a non-zero code (not by a signal).
    pub fn assert_failure(&self) -> &Output {
        match self.code() {
            Some(0) => panic!("command succeeded, expected a failure:\n{}", self.describe()),
            None => panic!("killed by a signal instead of exiting:\n{}", self.describe()),
            Some(_) => self,
        }
    }

    /// Stdout parsed as JSON.
    pub fn stdout_json(&self) -> serde_json::Value {
        serde_json::from_str(&self.stdout)
            .unwrap_or_else(|e| panic!("stdout is not JSON ({e}):\n{}", self.describe()))
    }
}

// ---------------------------------------------------------------------------
// Daemons
// ---------------------------------------------------------------------------

/// Shared by a daemon and its watchdog thread, so the watchdog never signals
/// a process group whose leader has been reaped (its pid may be reused).
#[derive(Default)]
struct Reaping {
    reaped: bool,
    killed_by_watchdog: bool,
}

/// A started process: killed with its process group and reaped on drop, its
/// stdout and stderr in a log printed when the test fails, and killed by a
/// watchdog thread after its command's deadline.
pub struct Daemon {
    role: String,
    command: TestCommand,
    log: PathBuf,
    child: Child,
    exited: Option<ExitStatus>,
    /// Still running when it was dropped (and so killed).
    killed_on_drop: bool,
    reaping: Arc<Mutex<Reaping>>,
    disarm: Option<mpsc::Sender<()>>,
    watchdog: Option<JoinHandle<()>>,
}

impl Daemon {
    fn start(command: TestCommand, role: &str, log: &Path) -> Daemon {
        let open = || {
            OpenOptions::new()
                .create(true)
                .append(true)
                .open(log)
                .unwrap_or_else(|e| panic!("cannot open the log {}: {e}", log.display()))
        };
        let line = command.line();
        let child = command
            .command(open(), open())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {role}, `{line}`: {e}"));
        let reaping = Arc::new(Mutex::new(Reaping::default()));
        let (tx, rx) = mpsc::channel::<()>();
        let (pid, limit, shared, who) = (child.id(), command.deadline, reaping.clone(), role.to_string());
        let watchdog = std::thread::spawn(move || {
            if let Err(mpsc::RecvTimeoutError::Timeout) = rx.recv_timeout(limit) {
                let mut r = shared.lock().unwrap_or_else(|e| e.into_inner());
                if !r.reaped {
                    eprintln!("watchdog: {who} ran longer than {limit:?}; killing it");
                    r.killed_by_watchdog = true;
                    kill_group(pid, "KILL");
                }
            }
        });
        Daemon {
            role: role.to_string(),
            command,
            log: log.to_path_buf(),
            child,
            exited: None,
            killed_on_drop: false,
            reaping,
            disarm: Some(tx),
            watchdog: Some(watchdog),
        }
    }

    pub fn role(&self) -> &str {
        &self.role
    }

    /// The command it was started with (to start it again).
    pub fn command(&self) -> &TestCommand {
        &self.command
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    pub fn log_path(&self) -> &Path {
        &self.log
    }

    /// Everything in its log so far.
    pub fn log(&self) -> String {
        String::from_utf8_lossy(&fs::read(&self.log).unwrap_or_default()).into_owned()
    }

    /// Its exit status, once [`try_wait`](Self::try_wait) or another wait has seen it.
    pub fn exited(&self) -> Option<ExitStatus> {
        self.exited
    }

    /// Whether its watchdog killed it.
    pub fn killed_by_watchdog(&self) -> bool {
        self.reaping
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .killed_by_watchdog
    }

    /// Its exit status if it has exited (it is reaped then).
    pub fn try_wait(&mut self) -> Option<ExitStatus> {
        if self.exited.is_none() {
            let mut r = self.reaping.lock().unwrap_or_else(|e| e.into_inner());
            if let Some(status) = self.child.try_wait().ok().flatten() {
                r.reaped = true;
                self.exited = Some(status);
            }
        }
        self.exited
    }

    /// Waits up to `limit` for it to exit; its status, or `None` if it is still running.
    pub fn wait_timeout(&mut self, limit: Duration) -> Option<ExitStatus> {
        let deadline = Instant::now() + limit;
        loop {
            if let Some(s) = self.try_wait() {
                return Some(s);
            }
            if Instant::now() > deadline {
                return None;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// SIGKILLs its process group and reaps it.
    pub fn kill(&mut self) -> ExitStatus {
        if let Some(s) = self.exited {
            return s;
        }
        let mut r = self.reaping.lock().unwrap_or_else(|e| e.into_inner());
        kill_group(self.child.id(), "KILL");
        let _ = self.child.kill();
        let status = self.child.wait().expect("waiting for a killed child");
        r.reaped = true;
        self.exited = Some(status);
        status
    }

    /// Sends `signal` (such as `TERM`) to the process alone, not its group;
    /// whether it was sent.
    pub fn signal(&self, sig: &str) -> bool {
        self.exited.is_none() && signal(self.child.id(), sig)
    }

    /// Its state and the end of its log, for a failure message.
    pub fn report(&self) -> String {
        let state = match self.exited {
            Some(s) if self.killed_by_watchdog() => format!("killed by its watchdog ({s})"),
            Some(_) if self.killed_on_drop => "running until the test ended".to_string(),
            Some(s) => format!("exited with {s}"),
            None => "running".to_string(),
        };
        format!(
            "--- {} ({state}): `{}`, log {} ---\n{}",
            self.role,
            self.command.line(),
            self.log.display(),
            tail(&self.log(), LOG_TAIL)
        )
    }
}

impl Drop for Daemon {
    fn drop(&mut self) {
        if self.try_wait().is_none() {
            self.killed_on_drop = true;
            self.kill();
        }
        drop(self.disarm.take());
        if let Some(t) = self.watchdog.take() {
            let _ = t.join();
        }
        if std::thread::panicking() {
            eprintln!("{}", self.report());
        }
    }
}

// ---------------------------------------------------------------------------
// Fleets
// ---------------------------------------------------------------------------

/// Held by every test that starts a fleet; see [`one_fleet_at_a_time`].
///
/// Dropping it (at the end of a test that did not fail) checks that the
/// fleets it named left nothing behind, waiting up to
/// [`LEFTOVER_PATIENCE`] for processes that are still exiting: no iceoryx2
/// node (alive or dead) named `paracord.FLEET.*`, no service named
/// `paracord/FLEET/*`, and, when no iceoryx2 node at all is alive under
/// the root (nobody else is using it), no file created under the root
/// (`paracord::fleet::ipc::ROOT_PATH`) or in `/dev/shm/iox2_*` while the
/// lock was held (other fleet tests wait for the lock, so such a file is a
/// leftover of this test's fleets, or of a `paracord bench` it ran).
pub struct FleetLock {
    names: Mutex<Vec<String>>,
    /// iceoryx2 files when the lock was taken.
    before: BTreeSet<PathBuf>,
    // Dropped in this order: the file lock, then the mutex.
    _file: File,
    _guard: MutexGuard<'static, ()>,
}

/// How long a released [`FleetLock`] waits for a fleet's resources to go.
pub const LEFTOVER_PATIENCE: Duration = Duration::from_secs(10);

/// The iceoryx2 root every paracord process uses.
pub fn iceoryx2_root() -> PathBuf {
    PathBuf::from(std::str::from_utf8(paracord::fleet::ipc::ROOT_PATH).expect("utf-8 root path"))
}

/// Every iceoryx2 file: under the root (its own `nodes` and `services`
/// directories aside), and the shared memory in `/dev/shm` (`iox2_*`; the
/// `*.global_mgmt` file iceoryx2 keeps for good aside).
pub fn iceoryx2_files() -> BTreeSet<PathBuf> {
    fn walk(dir: &Path, out: &mut BTreeSet<PathBuf>) {
        for e in fs::read_dir(dir).into_iter().flatten().flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, out);
            }
            out.insert(p);
        }
    }
    let root = iceoryx2_root();
    let mut out = BTreeSet::new();
    walk(&root, &mut out);
    out.remove(&root.join("nodes"));
    out.remove(&root.join("services"));
    for e in fs::read_dir("/dev/shm").into_iter().flatten().flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with("iox2_") && !name.ends_with(".global_mgmt") {
            out.insert(e.path());
        }
    }
    out
}

/// iceoryx2 nodes under the root: (name, alive) of those whose name starts
/// with `prefix` (`""`: every named node).
pub fn iceoryx2_nodes(prefix: &str) -> Vec<(String, bool)> {
    use iceoryx2::node::NodeView;
    use iceoryx2::prelude::{CallbackProgression, Node, NodeState};
    let mut out = Vec::new();
    let _ = Node::<paracord::fleet::ipc::Svc>::list(&paracord::fleet::ipc::config(), |state| {
        let (details, alive) = match &state {
            NodeState::Alive(v) => (v.details().clone(), true),
            NodeState::Dead(v) => (v.details().clone(), false),
            _ => (None, false),
        };
        if let Some(d) = details {
            if d.name().as_str().starts_with(prefix) {
                out.push((d.name().as_str().to_string(), alive));
            }
        }
        CallbackProgression::Continue
    });
    out
}

/// Whether any iceoryx2 node under the root is alive (named or not).
fn any_node_alive() -> bool {
    use iceoryx2::prelude::{CallbackProgression, Node, NodeState};
    let mut alive = false;
    let _ = Node::<paracord::fleet::ipc::Svc>::list(&paracord::fleet::ipc::config(), |state| {
        alive |= matches!(state, NodeState::Alive(_));
        CallbackProgression::Continue
    });
    alive
}

/// iceoryx2 services under the root whose name starts with `prefix`.
pub fn iceoryx2_services(prefix: &str) -> Vec<String> {
    use iceoryx2::prelude::{CallbackProgression, Service};
    let mut out = Vec::new();
    let _ = <paracord::fleet::ipc::Svc as Service>::list(&paracord::fleet::ipc::config(), |s| {
        let name = s.static_details.name().as_str();
        if name.starts_with(prefix) {
            out.push(name.to_string());
        }
        CallbackProgression::Continue
    });
    out
}

impl FleetLock {
    /// What the fleets named by this guard left behind (empty: nothing).
    /// Removes the journals the fleets' killed daemons left (as `paracord
    /// stop` would).
    fn remove_state_files(&self) {
        let names = self.names.lock().unwrap_or_else(|e| e.into_inner()).clone();
        for f in &names {
            for (_, journal) in paracord::fleet::journal::journals_of(f) {
                let _ = journal.remove();
            }
        }
    }

    fn leftovers(&self) -> Vec<String> {
        let names = self.names.lock().unwrap_or_else(|e| e.into_inner()).clone();
        let mut found = Vec::new();
        for f in &names {
            for (node, alive) in iceoryx2_nodes(&format!("paracord.{f}.")) {
                found.push(format!("node {node} ({})", if alive { "alive" } else { "dead" }));
            }
            for service in iceoryx2_services(&format!("paracord/{f}/")) {
                found.push(format!("service {service}"));
            }
            // State files of the fleet's publisher and trackers.
            for name in state_files(f) {
                found.push(format!(
                    "state file {}/{name}",
                    paracord::fleet::journal::STATE_DIR
                ));
            }
        }
        if found.is_empty() && !any_node_alive() {
            let now = iceoryx2_files();
            found.extend(
                now.difference(&self.before)
                    .map(|p| format!("file {}", p.display())),
            );
        }
        found
    }
}

/// The names of every file of `fleet` under the journals' directory.
pub fn state_files(fleet: &str) -> Vec<String> {
    std::fs::read_dir(paracord::fleet::journal::STATE_DIR)
        .map(|d| {
            d.flatten()
                .map(|e| e.file_name().to_string_lossy().to_string())
                .filter(|n| n.starts_with(&format!("{fleet}.")))
                .collect()
        })
        .unwrap_or_default()
}

/// Removes the resources of every dead iceoryx2 node under the root (as
/// any live paracord process does now and then), through a node of this
/// process that lives only for that.
pub fn clean_dead_nodes() {
    use iceoryx2::prelude::{NodeBuilder, NodeName, SignalHandlingMode};
    let name = format!("paracord.harness-cleanup.{}", std::process::id());
    let node = NodeName::new(&name).ok().and_then(|n| {
        NodeBuilder::new()
            .name(&n)
            .config(&paracord::fleet::ipc::config())
            .signal_handling_mode(SignalHandlingMode::Disabled)
            .create::<paracord::fleet::ipc::Svc>()
            .ok()
    });
    if let Some(node) = node {
        node.try_cleanup_dead_nodes();
    }
}

impl Drop for FleetLock {
    fn drop(&mut self) {
        if std::thread::panicking() {
            // A failed test's daemons were killed: remove what they left, so
            // that one failure does not leave the root dirty for the rest.
            clean_dead_nodes();
            self.remove_state_files();
            return;
        }
        let deadline = Instant::now() + LEFTOVER_PATIENCE;
        loop {
            let left = self.leftovers();
            if left.is_empty() {
                return;
            }
            if Instant::now() > deadline {
                let names = self.names.lock().unwrap_or_else(|e| e.into_inner()).clone();
                // Reported, then removed, so later tests start clean.
                clean_dead_nodes();
                self.remove_state_files();
                panic!(
                    "fleets {names:?} left iceoryx2 resources behind under {} ({LEFTOVER_PATIENCE:?} after the \
                     test):\n  {}",
                    iceoryx2_root().display(),
                    left.join("\n  ")
                );
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

/// Waits until no other fleet test runs, in this process (a mutex) or in
/// another test process of this target directory (a lock file), and holds
/// that until the guard is dropped.
pub fn one_fleet_at_a_time() -> FleetLock {
    static FLEET: Mutex<()> = Mutex::new(());
    let guard = FLEET.lock().unwrap_or_else(|e| e.into_inner());
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join("paracord-fleet.lock");
    let file = OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .unwrap_or_else(|e| panic!("cannot open {}: {e}", path.display()));
    if file.try_lock().is_err() {
        eprintln!("waiting for a fleet of another test process ({})", path.display());
        file.lock()
            .unwrap_or_else(|e| panic!("cannot lock {}: {e}", path.display()));
    }
    FleetLock {
        names: Mutex::new(Vec::new()),
        before: iceoryx2_files(),
        _file: file,
        _guard: guard,
    }
}

/// Where `paracord demo` keeps the logs of fleet `fleet`'s processes
/// (`$TMPDIR/paracord-FLEET`, src/fleet/demo.rs).
pub fn demo_log_dir(fleet: &str) -> PathBuf {
    std::env::temp_dir().join(format!("paracord-{fleet}"))
}

impl FleetLock {
    /// A fleet name no other test, process or call uses: `t-TEST-PID-N`
    /// (`TEST` short: the name must stay within 48 characters).
    pub fn fleet_name(&self, test: &str) -> String {
        let name = format!("t-{test}-{}-{}", std::process::id(), unique());
        assert!(name.len() <= 48, "fleet name {name:?} is too long");
        self.names
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(name.clone());
        name
    }
}
