//! A real `roscore` (Debian `ros-core`) on a free private port for one test, and the
//! processes that talk to it: ROS CLI tools, `/usr/bin/python3` scripts (rospy), our
//! binary as a node, and "test children" (see below). Everything started here is
//! stopped by PID when its handle drops, also when the test panics: roscore with SIGINT
//! (it then stops its rosmaster and rosout, which run in their own process groups),
//! with SIGKILL of it and its recorded children after a timeout; peers with SIGINT,
//! then SIGKILL.
//!
//! Declare the [`Roscore`] first in a test, so that it drops last.
//!
//! ## rosrust in tests: one `rosrust::init` per process
//! rosrust's node is process-global, can be initialised only once, and reads the master
//! URI from `ROS_MASTER_URI` (or a `__master:=` argument) at init. A test that needs our
//! own rosrust node therefore re-runs its own test binary as a child process, filtered
//! to that one test, with the roscore's environment and [`CHILD_ENV`] set
//! ([`Roscore::spawn_test_child`]); the test function starts with
//! `if is_test_child("name") { …node side…; return; }`. Each test gets a fresh process,
//! a fresh rosrust, and its own roscore. Extra `a:=b` arguments reach rosrust as
//! remappings (libtest takes them as filters that match no test).

use std::collections::BTreeSet;
use std::fs::File;
use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use nix::sys::signal::{Signal, kill};
use nix::unistd::Pid;

/// Environment variable naming the test a test child runs the node side of.
pub const CHILD_ENV: &str = "WBS_ROS_TEST_CHILD";

/// How long roscore may take to answer (2 shared cores, cold Python imports).
const START_TIMEOUT: Duration = Duration::from_secs(60);
/// How long a SIGINT'ed process may take to exit before SIGKILL.
const STOP_TIMEOUT: Duration = Duration::from_secs(10);

/// Whether this process is the test child of `test_name` (see the module docs).
#[must_use]
pub fn is_test_child(test_name: &str) -> bool {
    std::env::var(CHILD_ENV).is_ok_and(|name| name == test_name)
}

/// A running `roscore -p PORT` with its own `ROS_HOME`, stopped on drop.
pub struct Roscore {
    process: Option<Child>,
    port: u16,
    master_uri: String,
    dir: tempfile::TempDir,
}

impl Roscore {
    /// Starts roscore on a free port and waits until the master answers and `/rosout`
    /// is up. Panics (failing the test) with roscore's output if it does not start.
    #[must_use]
    pub fn start() -> Roscore {
        let mut last_output = String::new();
        for _attempt in 0..3 {
            let port = free_port();
            let dir = tempfile::Builder::new()
                .prefix("wbs-roscore-")
                .tempdir()
                .expect("temp dir for ROS_HOME");
            let master_uri = format!("http://127.0.0.1:{port}/");
            let log_path = dir.path().join("roscore.log");
            let log = File::create(&log_path).expect("roscore log file");
            let mut command = Command::new("roscore");
            command
                .arg("-p")
                .arg(port.to_string())
                .stdin(Stdio::null())
                .stdout(log.try_clone().expect("dup log"))
                .stderr(log);
            apply_env(&mut command, &master_uri, dir.path());
            let process = command
                .spawn()
                .expect("start roscore (Debian package ros-core)");
            let mut core = Roscore {
                process: Some(process),
                port,
                master_uri,
                dir,
            };
            match core.wait_until_ready() {
                Ok(()) => return core,
                Err(reason) => {
                    core.stop();
                    last_output = format!(
                        "{reason}; roscore output:\n{}",
                        std::fs::read_to_string(&log_path).unwrap_or_default()
                    );
                }
            }
        }
        panic!("roscore did not start: {last_output}");
    }

    /// Stops the master (as [`Self::stop`]) and starts a new one on the same port and
    /// `ROS_HOME` (a master that died and came back). Panics if it does not come up.
    pub fn restart(&mut self) {
        self.stop();
        let log_path = self.dir.path().join("roscore-restart.log");
        let log = File::create(&log_path).expect("roscore log file");
        let mut command = Command::new("roscore");
        command
            .arg("-p")
            .arg(self.port.to_string())
            .stdin(Stdio::null())
            .stdout(log.try_clone().expect("dup log"))
            .stderr(log);
        apply_env(&mut command, &self.master_uri, self.dir.path());
        self.process = Some(command.spawn().expect("restart roscore"));
        if let Err(reason) = self.wait_until_ready() {
            panic!(
                "roscore did not restart: {reason}\n{}",
                std::fs::read_to_string(&log_path).unwrap_or_default()
            );
        }
    }

    fn wait_until_ready(&mut self) -> Result<(), String> {
        let deadline = Instant::now() + START_TIMEOUT;
        while Instant::now() < deadline {
            if let Some(process) = self.process.as_mut() {
                if let Ok(Some(status)) = process.try_wait() {
                    return Err(format!("roscore exited early ({status})"));
                }
            }
            if let Ok(state) = self.system_state() {
                if state
                    .subscribers
                    .iter()
                    .any(|(topic, _)| topic == "/rosout")
                {
                    return self.check_master_is_ours();
                }
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        Err(format!("no answer within {START_TIMEOUT:?}"))
    }

    /// The port was free when chosen; make sure the master answering on it is ours (a
    /// child of our roscore), not another test's that took the port meanwhile.
    fn check_master_is_ours(&self) -> Result<(), String> {
        let reply = xmlrpc_call(self.port, "getPid", &["/wbs_test_harness"])?;
        let ours = self.process_tree();
        match reply.get(2) {
            Some(XmlRpc::Int(pid)) if ours.iter().any(|&p| i64::from(p) == *pid) => Ok(()),
            other => Err(format!(
                "the master on port {} (pid {other:?}) is not ours ({ours:?})",
                self.port
            )),
        }
    }

    /// `http://127.0.0.1:PORT/`.
    #[must_use]
    pub fn master_uri(&self) -> &str {
        &self.master_uri
    }

    /// The master's port.
    #[must_use]
    pub fn port(&self) -> u16 {
        self.port
    }

    /// PIDs of roscore and everything below it (rosmaster, rosout), while it runs.
    #[must_use]
    pub fn process_tree(&self) -> Vec<i32> {
        self.process.as_ref().map_or_else(Vec::new, |process| {
            let mut pids = descendants(process.id());
            pids.push(i32::try_from(process.id()).unwrap_or(-1));
            pids
        })
    }

    /// The temporary `ROS_HOME` (logs under `log/`); removed on drop.
    #[must_use]
    pub fn home(&self) -> &Path {
        self.dir.path()
    }

    /// A command for `program` with this master's environment (`ROS_MASTER_URI`,
    /// `ROS_IP=127.0.0.1`, `ROS_HOME`, `ROS_LOG_DIR`; `ROS_HOSTNAME`, `ROS_NAMESPACE`,
    /// `PYTHONPATH`, `PYTHONHOME` removed) and stdin from /dev/null.
    #[must_use]
    pub fn command(&self, program: impl AsRef<std::ffi::OsStr>) -> Command {
        let mut command = Command::new(program);
        command.stdin(Stdio::null());
        apply_env(&mut command, &self.master_uri, self.dir.path());
        command
    }

    /// A command running `/usr/bin/python3 script args…` (Debian's Python, which has
    /// rospy and the message packages) against this master.
    #[must_use]
    pub fn python(&self, script: impl AsRef<Path>) -> Command {
        let mut command = self.command("/usr/bin/python3");
        command.arg(script.as_ref());
        command
    }

    /// A command running `tests/scripts/publish_once.py`: one message on `topic` of
    /// type `kind` (e.g. `std_msgs/String`) given as rostopic's YAML (`data: e_start`),
    /// latched until a subscriber has connected (up to 60 s; then it exits 1). Unlike
    /// `rostopic pub -1`, which latches for 3 s only, a slow connection on a loaded
    /// machine does not lose the message.
    #[must_use]
    pub fn publish_once_command(&self, topic: &str, kind: &str, yaml: &str) -> Command {
        let mut command = self
            .python(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scripts/publish_once.py"));
        command.args([topic, kind, yaml]);
        command
    }

    /// Publishes one message as [`Roscore::publish_once_command`] does and waits until
    /// a subscriber has it; panics with the peer's output when none connects in time.
    pub fn publish_once(&self, topic: &str, kind: &str, yaml: &str) {
        let command = self.publish_once_command(topic, kind, yaml);
        self.run(command, Duration::from_secs(90))
            .assert_success(&format!("publish_once.py {topic}"));
    }

    /// Runs a command to completion (at most `timeout`, then it is killed and this
    /// panics); returns its status and output.
    #[must_use]
    pub fn run(&self, command: Command, timeout: Duration) -> Finished {
        let mut child = self.spawn("run", command);
        match child.wait_timeout(timeout) {
            Some(status) => child.finished(status),
            None => {
                let status = child.stop();
                panic!(
                    "{} did not finish within {timeout:?} ({status}); output:\n{}",
                    child.label,
                    child.output()
                );
            }
        }
    }

    /// Starts `command` in the background, its stdout and stderr going to files in the
    /// ROS home; `label` names it in messages. Stopped when the handle drops.
    #[must_use]
    pub fn spawn(&self, label: &str, mut command: Command) -> Peer {
        static COUNTER: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let index = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let safe: String = label
            .chars()
            .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
            .collect();
        let stdout_path = self.dir.path().join(format!("{index:03}-{safe}.stdout"));
        let stderr_path = self.dir.path().join(format!("{index:03}-{safe}.stderr"));
        command
            .stdout(File::create(&stdout_path).expect("stdout file"))
            .stderr(File::create(&stderr_path).expect("stderr file"));
        let child = command
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {label}: {e}"));
        Peer {
            child: Some(child),
            label: label.to_owned(),
            stdout_path,
            stderr_path,
        }
    }

    /// Starts a ROS node binary (e.g. `env!("CARGO_BIN_EXE_whole_body_servo")`) with
    /// `args` (subcommand, `__name:=…`, remappings, `_param:=value`).
    #[must_use]
    pub fn spawn_node<I, S>(&self, binary: impl AsRef<Path>, args: I) -> Peer
    where
        I: IntoIterator<Item = S>,
        S: AsRef<std::ffi::OsStr>,
    {
        let binary = binary.as_ref();
        let mut command = self.command(binary);
        command.args(args);
        let label = binary
            .file_name()
            .map_or_else(|| "node".to_owned(), |n| n.to_string_lossy().into_owned());
        self.spawn(&label, command)
    }

    /// Re-runs the current test binary, filtered to `test_name`, as a child process
    /// with this master's environment and [`CHILD_ENV`]` = test_name`; `extra_args`
    /// (e.g. `__name:=x`, `a:=b`) reach `rosrust::init`. See the module docs.
    #[must_use]
    pub fn spawn_test_child(&self, test_name: &str, extra_args: &[&str]) -> Peer {
        let exe = std::env::current_exe().expect("path of the test binary");
        let mut command = self.command(exe);
        command
            .args([test_name, "--exact", "--nocapture", "--test-threads=1"])
            .args(extra_args)
            .env(CHILD_ENV, test_name);
        self.spawn(&format!("child-{test_name}"), command)
    }

    /// The master's `getSystemState`: publishers, subscribers and services by name.
    ///
    /// # Errors
    /// When the master does not answer or answers an error.
    pub fn system_state(&self) -> Result<SystemState, String> {
        let reply = xmlrpc_call(self.port, "getSystemState", &["/wbs_test_harness"])?;
        let lists = reply.get(2).ok_or("no state in reply")?;
        let section = |i: usize| -> Vec<(String, Vec<String>)> {
            lists
                .get(i)
                .and_then(XmlRpc::as_array)
                .map(|entries| {
                    entries
                        .iter()
                        .filter_map(|entry| {
                            let name = entry.get(0)?.as_str()?.to_owned();
                            let nodes = entry
                                .get(1)?
                                .as_array()?
                                .iter()
                                .filter_map(|n| n.as_str().map(str::to_owned))
                                .collect();
                            Some((name, nodes))
                        })
                        .collect()
                })
                .unwrap_or_default()
        };
        Ok(SystemState {
            publishers: section(0),
            subscribers: section(1),
            services: section(2),
        })
    }

    /// Waits until `condition(state)` holds; false after `timeout`.
    pub fn wait_for(&self, timeout: Duration, condition: impl Fn(&SystemState) -> bool) -> bool {
        let deadline = Instant::now() + timeout;
        loop {
            if self.system_state().is_ok_and(|state| condition(&state)) {
                return true;
            }
            if Instant::now() >= deadline {
                return false;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Waits until `node` (e.g. `/talker`) publishes `topic`.
    pub fn wait_for_publisher(&self, topic: &str, node: &str, timeout: Duration) -> bool {
        self.wait_for(timeout, |state| state.has_publisher(topic, node))
    }

    /// Waits until `node` subscribes to `topic`.
    pub fn wait_for_subscriber(&self, topic: &str, node: &str, timeout: Duration) -> bool {
        self.wait_for(timeout, |state| state.has_subscriber(topic, node))
    }

    /// Stops roscore: SIGINT, then SIGKILL of it and its children after [`STOP_TIMEOUT`].
    pub fn stop(&mut self) {
        let Some(mut process) = self.process.take() else {
            return;
        };
        // rosmaster and rosout run in their own process groups: remember them in case
        // roscore has to be killed and cannot stop them itself.
        let children = descendants(process.id());
        let _ = stop_process(&mut process, STOP_TIMEOUT);
        for pid in children {
            if process_alive(pid) {
                let _ = kill(Pid::from_raw(pid), Signal::SIGKILL);
            }
        }
    }
}

impl Drop for Roscore {
    fn drop(&mut self) {
        self.stop();
    }
}

/// The master's registrations.
#[derive(Debug, Default)]
pub struct SystemState {
    /// `(topic, publishing nodes)`.
    pub publishers: Vec<(String, Vec<String>)>,
    /// `(topic, subscribing nodes)`.
    pub subscribers: Vec<(String, Vec<String>)>,
    /// `(service, providing nodes)`.
    pub services: Vec<(String, Vec<String>)>,
}

impl SystemState {
    /// Whether `node` publishes `topic`.
    #[must_use]
    pub fn has_publisher(&self, topic: &str, node: &str) -> bool {
        self.publishers
            .iter()
            .any(|(t, nodes)| t == topic && nodes.iter().any(|n| n == node))
    }

    /// The topics `node` publishes.
    #[must_use]
    pub fn published_by(&self, node: &str) -> Vec<&str> {
        self.publishers
            .iter()
            .filter(|(_, nodes)| nodes.iter().any(|n| n == node))
            .map(|(t, _)| t.as_str())
            .collect()
    }

    /// Whether `node` subscribes to `topic`.
    #[must_use]
    pub fn has_subscriber(&self, topic: &str, node: &str) -> bool {
        self.subscribers
            .iter()
            .any(|(t, nodes)| t == topic && nodes.iter().any(|n| n == node))
    }
}

/// A process started by [`Roscore`]: stopped (SIGINT, then SIGKILL) on drop.
pub struct Peer {
    child: Option<Child>,
    /// Name in messages.
    pub label: String,
    stdout_path: PathBuf,
    stderr_path: PathBuf,
}

/// A finished process: status and output.
#[derive(Debug)]
pub struct Finished {
    /// Exit status.
    pub status: ExitStatus,
    /// Everything it wrote to stdout.
    pub stdout: String,
    /// Everything it wrote to stderr.
    pub stderr: String,
}

impl Finished {
    /// Panics with the output unless this test child ([`Roscore::spawn_test_child`])
    /// exited 0 having run its one test: a child that matched no test (a renamed
    /// function) also exits 0, after "0 passed".
    pub fn assert_test_child_passed(&self, what: &str) {
        self.assert_success(what);
        assert!(
            self.stdout.contains("test result: ok. 1 passed"),
            "{what} ran no test:\nstdout:\n{}\nstderr:\n{}",
            self.stdout,
            self.stderr
        );
    }

    /// Panics with the output unless the process exited with status 0.
    pub fn assert_success(&self, what: &str) {
        assert!(
            self.status.success(),
            "{what} failed ({}):\nstdout:\n{}\nstderr:\n{}",
            self.status,
            self.stdout,
            self.stderr
        );
    }
}

/// The first message a `rostopic echo` printed (`stdout`), parsed as the YAML rostopic
/// writes: never match its text, rostopic folds long strings over lines.
///
/// # Panics
/// When the output is not YAML.
#[must_use]
pub fn first_echoed_message(stdout: &str) -> serde_norway::Value {
    let first = stdout.split("\n---").next().unwrap_or_default();
    serde_norway::from_str(first)
        .unwrap_or_else(|e| panic!("rostopic output is not YAML ({e}): {stdout}"))
}

impl Peer {
    /// The OS process id.
    #[must_use]
    pub fn pid(&self) -> Option<u32> {
        self.child.as_ref().map(Child::id)
    }

    /// Waits for exit up to `timeout`; `None` if it is still running.
    pub fn wait_timeout(&mut self, timeout: Duration) -> Option<ExitStatus> {
        let child = self.child.as_mut()?;
        wait_timeout(child, timeout)
    }

    /// Waits up to `timeout` for it to exit by itself; panics (with its output) if it
    /// does not.
    #[must_use]
    pub fn wait_finished(mut self, timeout: Duration) -> Finished {
        match self.wait_timeout(timeout) {
            Some(status) => self.finished(status),
            None => {
                let status = self.stop();
                panic!(
                    "{} did not finish within {timeout:?} ({status}); output:\n{}",
                    self.label,
                    self.output()
                );
            }
        }
    }

    /// SIGINT, wait up to 10 s, then SIGKILL; returns how it ended.
    pub fn stop(&mut self) -> String {
        match self.child.take() {
            Some(mut child) => match stop_process(&mut child, STOP_TIMEOUT) {
                Ok(status) => status.to_string(),
                Err(e) => format!("could not stop: {e}"),
            },
            None => "not running".to_owned(),
        }
    }

    /// Its stdout so far.
    #[must_use]
    pub fn stdout(&self) -> String {
        std::fs::read_to_string(&self.stdout_path).unwrap_or_default()
    }

    /// Its stderr so far.
    #[must_use]
    pub fn stderr(&self) -> String {
        std::fs::read_to_string(&self.stderr_path).unwrap_or_default()
    }

    /// Stdout and stderr so far, labelled, for failure messages.
    #[must_use]
    pub fn output(&self) -> String {
        format!(
            "--- {} stdout ---\n{}--- {} stderr ---\n{}",
            self.label,
            self.stdout(),
            self.label,
            self.stderr()
        )
    }

    fn finished(&mut self, status: ExitStatus) -> Finished {
        self.child = None;
        Finished {
            status,
            stdout: self.stdout(),
            stderr: self.stderr(),
        }
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        let _ = self.stop();
    }
}

fn apply_env(command: &mut Command, master_uri: &str, home: &Path) {
    command
        .env("ROS_MASTER_URI", master_uri)
        .env("ROS_IP", "127.0.0.1")
        .env("ROS_HOME", home)
        .env("ROS_LOG_DIR", home.join("log"))
        .env("PYTHONUNBUFFERED", "1")
        .env_remove("ROS_HOSTNAME")
        .env_remove("ROS_NAMESPACE")
        .env_remove("PYTHONPATH")
        .env_remove("PYTHONHOME")
        .env_remove(CHILD_ENV);
}

/// A TCP port that was free a moment ago (bound to port 0, then released).
fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|listener| listener.local_addr())
        .map(|address| address.port())
        .expect("bind a free local port")
}

fn wait_timeout(child: &mut Child, timeout: Duration) -> Option<ExitStatus> {
    let deadline = Instant::now() + timeout;
    loop {
        match child.try_wait() {
            Ok(Some(status)) => return Some(status),
            Ok(None) if Instant::now() < deadline => std::thread::sleep(Duration::from_millis(20)),
            _ => return None,
        }
    }
}

/// SIGINT by PID, wait up to `timeout`, then SIGKILL and reap.
fn stop_process(child: &mut Child, timeout: Duration) -> std::io::Result<ExitStatus> {
    if let Some(status) = child.try_wait()? {
        return Ok(status);
    }
    let pid = Pid::from_raw(i32::try_from(child.id()).expect("pid fits i32"));
    let _ = kill(pid, Signal::SIGINT);
    if let Some(status) = wait_timeout(child, timeout) {
        return Ok(status);
    }
    child.kill()?;
    child.wait()
}

/// Whether process `pid` exists and is not a zombie.
#[must_use]
pub fn process_alive(pid: i32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|stat| {
        stat.rfind(')')
            .and_then(|i| stat[i + 1..].split_whitespace().next())
            .is_some_and(|state| state != "Z" && state != "X")
    })
}

/// PIDs of all processes below `root` (from /proc, by parent PID).
fn descendants(root: u32) -> Vec<i32> {
    let mut parents: Vec<(i32, i32)> = Vec::new();
    if let Ok(entries) = std::fs::read_dir("/proc") {
        for entry in entries.flatten() {
            let Ok(pid) = entry.file_name().to_string_lossy().parse::<i32>() else {
                continue;
            };
            let Ok(stat) = std::fs::read_to_string(entry.path().join("stat")) else {
                continue;
            };
            // "pid (comm) state ppid …"; comm may contain spaces and parentheses.
            let Some(after) = stat.rfind(')').map(|i| &stat[i + 1..]) else {
                continue;
            };
            if let Some(ppid) = after.split_whitespace().nth(1).and_then(|p| p.parse().ok()) {
                parents.push((pid, ppid));
            }
        }
    }
    let mut found: BTreeSet<i32> = BTreeSet::new();
    let mut frontier = vec![i32::try_from(root).unwrap_or(-1)];
    while let Some(parent) = frontier.pop() {
        for &(pid, ppid) in &parents {
            if ppid == parent && found.insert(pid) {
                frontier.push(pid);
            }
        }
    }
    found.into_iter().collect()
}

/// An XML-RPC value, as much as the master's replies need.
#[derive(Debug, Clone, PartialEq)]
pub enum XmlRpc {
    /// `<int>` / `<i4>`.
    Int(i64),
    /// `<boolean>`.
    Bool(bool),
    /// `<double>`.
    Double(f64),
    /// `<string>` or untyped.
    Str(String),
    /// `<array>`.
    Array(Vec<XmlRpc>),
    /// `<struct>`.
    Struct(Vec<(String, XmlRpc)>),
}

impl XmlRpc {
    /// The `i`-th element of an array.
    #[must_use]
    pub fn get(&self, i: usize) -> Option<&XmlRpc> {
        self.as_array()?.get(i)
    }

    /// The elements of an array.
    #[must_use]
    pub fn as_array(&self) -> Option<&[XmlRpc]> {
        match self {
            XmlRpc::Array(items) => Some(items),
            _ => None,
        }
    }

    /// The text of a string.
    #[must_use]
    pub fn as_str(&self) -> Option<&str> {
        match self {
            XmlRpc::Str(text) => Some(text),
            _ => None,
        }
    }

    fn parse(value: roxmltree::Node<'_, '_>) -> Result<XmlRpc, String> {
        let Some(typed) = value.children().find(roxmltree::Node::is_element) else {
            return Ok(XmlRpc::Str(value.text().unwrap_or_default().to_owned()));
        };
        let text = typed.text().unwrap_or_default().trim();
        Ok(match typed.tag_name().name() {
            "int" | "i4" => XmlRpc::Int(text.parse().map_err(|e| format!("int {text}: {e}"))?),
            "boolean" => XmlRpc::Bool(text == "1"),
            "double" => XmlRpc::Double(text.parse().map_err(|e| format!("double {text}: {e}"))?),
            "string" => XmlRpc::Str(typed.text().unwrap_or_default().to_owned()),
            "array" => {
                let data = elements(typed, "data").next().ok_or("array without data")?;
                XmlRpc::Array(
                    elements(data, "value")
                        .map(XmlRpc::parse)
                        .collect::<Result<_, _>>()?,
                )
            }
            "struct" => XmlRpc::Struct(
                elements(typed, "member")
                    .map(|member| {
                        let name = elements(member, "name")
                            .next()
                            .and_then(|n| n.text())
                            .unwrap_or_default()
                            .to_owned();
                        let value = elements(member, "value")
                            .next()
                            .ok_or("member without value")?;
                        Ok((name, XmlRpc::parse(value)?))
                    })
                    .collect::<Result<_, String>>()?,
            ),
            other => return Err(format!("unsupported XML-RPC type {other}")),
        })
    }
}

/// The child elements of `node` named `name`.
fn elements<'a, 'input>(
    node: roxmltree::Node<'a, 'input>,
    name: &'static str,
) -> impl Iterator<Item = roxmltree::Node<'a, 'input>> {
    node.children()
        .filter(move |c| c.is_element() && c.has_tag_name(name))
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Calls `method(params…)` (string parameters) on the master at 127.0.0.1:`port`;
/// returns the reply `[code, status, value]` once `code` is 1.
fn xmlrpc_call(port: u16, method: &str, params: &[&str]) -> Result<XmlRpc, String> {
    let params: String = params
        .iter()
        .map(|p| {
            format!(
                "<param><value><string>{}</string></value></param>",
                escape(p)
            )
        })
        .collect();
    let body = format!(
        "<?xml version=\"1.0\"?><methodCall><methodName>{method}</methodName><params>{params}</params></methodCall>"
    );
    let mut stream = TcpStream::connect(("127.0.0.1", port)).map_err(|e| e.to_string())?;
    stream
        .set_read_timeout(Some(Duration::from_secs(5)))
        .map_err(|e| e.to_string())?;
    write!(
        stream,
        "POST /RPC2 HTTP/1.0\r\nHost: 127.0.0.1:{port}\r\nContent-Type: text/xml\r\nContent-Length: {}\r\n\r\n{body}",
        body.len()
    )
    .map_err(|e| e.to_string())?;
    let mut reply = String::new();
    stream
        .read_to_string(&mut reply)
        .map_err(|e| e.to_string())?;
    let xml = reply
        .split_once("\r\n\r\n")
        .map(|(_, body)| body)
        .ok_or("no HTTP body")?;
    let document = roxmltree::Document::parse(xml).map_err(|e| e.to_string())?;
    let value = document
        .descendants()
        .find(|n| n.has_tag_name("param"))
        .and_then(|param| param.children().find(|c| c.has_tag_name("value")))
        .ok_or("no value in reply")?;
    let reply = XmlRpc::parse(value)?;
    match reply.get(0) {
        Some(XmlRpc::Int(1)) => Ok(reply),
        _ => Err(format!("master error: {reply:?}")),
    }
}
