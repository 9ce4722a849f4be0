//! Running LAMMPS as a child process: its command from `[dem] command`,
//! its CPU seconds from `wait4` (the child and the processes it waited
//! for: all MPI ranks under `mpirun`), and its first error from its log.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

use super::DemSettings;
use crate::{Error, Result};

/// What a finished LAMMPS run cost.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cost {
    pub wall_seconds: f64,
    /// user + system CPU seconds of LAMMPS (all ranks).
    pub cpu_seconds: f64,
}

/// The log LAMMPS writes in its folder.
pub const LOG_NAME: &str = "log.lammps";
/// LAMMPS's standard output and error.
pub const OUTPUT_NAME: &str = "lammps.out";

/// Run `settings.command -in INPUT -log log.lammps -screen none -nocite`
/// followed by `extra` in `dir`, and wait for it. A command that cannot
/// be started is bad input (with how to install LAMMPS); a run that
/// fails is an internal error quoting the log's first `ERROR` line.
/// `started` is called with the child's process id once it runs.
pub fn run(
    settings: &DemSettings,
    dir: &Path,
    input: &str,
    extra: &[String],
    started: &mut dyn FnMut(u32),
) -> Result<Cost> {
    super::check_command(settings)?;
    let output = std::fs::File::create(dir.join(OUTPUT_NAME))
        .map_err(|e| Error::internal(format!("{}: {e}", dir.join(OUTPUT_NAME).display())))?;
    let errors = output
        .try_clone()
        .map_err(|e| Error::internal(format!("{OUTPUT_NAME}: {e}")))?;
    let wall = Instant::now();
    let mut command = Command::new(&settings.command[0]);
    command
        .args(&settings.command[1..])
        .args(["-in", input, "-log", LOG_NAME, "-screen", "none", "-nocite"])
        .args(extra)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(output)
        .stderr(errors);
    end_with_this_thread(&mut command);
    let child = command.spawn().map_err(|e| {
        Error::input(format!(
            "cannot start LAMMPS (`{}`): {e}; {}",
            settings.command.join(" "),
            super::INSTALL_HINT
        ))
    })?;
    let pid = child.id();
    started(pid);
    let mut status: libc::c_int = 0;
    // SAFETY: an all-zero rusage is a valid value of the plain C struct.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: wait4 writes the status and the rusage of our own child,
    // which `child` (never waited on through std) does not reap.
    let rc = loop {
        let rc = unsafe { libc::wait4(pid as libc::pid_t, &mut status, 0, &mut usage) };
        if rc == -1 && std::io::Error::last_os_error().kind() == std::io::ErrorKind::Interrupted {
            continue;
        }
        break rc;
    };
    drop(child);
    if rc == -1 {
        return Err(Error::internal(format!(
            "waiting for LAMMPS: {}",
            std::io::Error::last_os_error()
        )));
    }
    let seconds = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    let cost = Cost {
        wall_seconds: wall.elapsed().as_secs_f64(),
        cpu_seconds: seconds(usage.ru_utime) + seconds(usage.ru_stime),
    };
    let exited_ok = libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0;
    if !exited_ok {
        let how = if libc::WIFEXITED(status) {
            format!("exit status {}", libc::WEXITSTATUS(status))
        } else {
            format!("signal {}", libc::WTERMSIG(status))
        };
        return Err(Error::internal(format!(
            "LAMMPS (`{}`) in {} failed with {how}: {}",
            settings.command.join(" "),
            dir.display(),
            first_error(dir)
        )));
    }
    Ok(cost)
}

/// The first `ERROR` line of the log (or of LAMMPS's output), else a
/// pointer to the files.
fn first_error(dir: &Path) -> String {
    for name in [LOG_NAME, OUTPUT_NAME] {
        if let Ok(text) = std::fs::read_to_string(dir.join(name))
            && let Some(line) = text.lines().find(|l| l.contains("ERROR"))
        {
            return format!("{} (in {name})", line.trim());
        }
    }
    format!("see {LOG_NAME} and {OUTPUT_NAME} there")
}

/// LAMMPS's version line ("LAMMPS (29 Sep 2021 - Update 2)") from the
/// log in `dir`, if there.
pub fn version(dir: &Path) -> Option<String> {
    let text = std::fs::read_to_string(dir.join(LOG_NAME)).ok()?;
    text.lines()
        .find(|l| l.starts_with("LAMMPS ("))
        .map(|l| l.trim().to_string())
}

/// LAMMPS gets SIGTERM if the thread that started it ends without ending
/// it (edgas killed with SIGKILL, say): else it could wait for ever on the
/// control FIFO that nobody will write. The thread waits for the child, so
/// this fires only when the process dies.
#[cfg(target_os = "linux")]
fn end_with_this_thread(command: &mut Command) {
    use std::os::unix::process::CommandExt;
    // SAFETY: prctl is async-signal-safe and touches no memory of the
    // parent, as pre_exec requires.
    unsafe {
        command.pre_exec(|| {
            if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
}

#[cfg(not(target_os = "linux"))]
fn end_with_this_thread(_: &mut Command) {}
