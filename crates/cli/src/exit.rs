//! The exit status of every `exo` command, from one table (docs/exit-codes.md), and the one
//! way errors are printed.
//!
//! A command returns `anyhow::Result<Status>`. An error carries its status either explicitly
//! ([`StatusExt::status`], e.g. a usage error found after parsing) or by its type (a profile,
//! design or log error is bad input); anything else is a failed command. A write to a closed
//! standard output (`exo review LOG | head -c1`) ends quietly with 141, the status a shell
//! reports for a process ended by SIGPIPE, as the classic tools do; any other stdout error
//! (`>/dev/full`) is an output error and is printed.

use std::fmt;
use std::process::ExitCode;

/// The exit statuses of `exo` (docs/exit-codes.md is the same table).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// 0: the command did what was asked.
    Success,
    /// 1: the command ran and failed (a simulated run whose controller died or hung; its log
    /// is finalised).
    Failed,
    /// 2: bad command line: an unknown option, a value out of range (clap's own status too).
    Usage,
    /// 3: an input file cannot be used: missing, unreadable, malformed, or holding nothing
    /// readable.
    BadInput,
    /// 4: the output cannot be written: an existing file without `--force`, a path that would
    /// overwrite an input, a full disk, a closed or full standard output.
    Output,
    /// 5: an incomplete (truncated or damaged) log: `exo review --strict` read one, `exo
    /// replay` was given one (it needs the whole run).
    Incomplete,
    /// 6: `exo replay`: the controller with the logged profile did not reproduce a logged
    /// torque frame bit for bit.
    ReplayDiffers,
    /// 128 + N: stopped by signal N (SIGINT 130, SIGTERM 143); a simulated run's log is
    /// finalised first.
    Signal(i32),
    /// 141 (128 + SIGPIPE): standard output was closed by its reader; nothing is printed.
    BrokenPipe,
}

impl Status {
    /// The numeric exit status.
    pub fn code(self) -> u8 {
        match self {
            Status::Success => 0,
            Status::Failed => 1,
            Status::Usage => 2,
            Status::BadInput => 3,
            Status::Output => 4,
            Status::Incomplete => 5,
            Status::ReplayDiffers => 6,
            Status::Signal(n) => 128u8.saturating_add(n.clamp(0, 127) as u8),
            Status::BrokenPipe => 141,
        }
    }
}

impl From<Status> for ExitCode {
    fn from(s: Status) -> ExitCode {
        ExitCode::from(s.code())
    }
}

/// An error with an explicit status. Its message is the wrapped error's, and its causes are
/// the wrapped error's causes, so printing is unchanged by the tag.
#[derive(Debug)]
pub struct Tagged {
    /// The status the error exits with.
    pub status: Status,
    inner: anyhow::Error,
}

impl fmt::Display for Tagged {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Display::fmt(&self.inner, f)
    }
}

impl std::error::Error for Tagged {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        self.inner.source()
    }
}

/// Tags an error with its exit status.
pub fn tag(status: Status, error: impl Into<anyhow::Error>) -> anyhow::Error {
    anyhow::Error::new(Tagged {
        status,
        inner: error.into(),
    })
}

/// A usage error (status 2) with this message.
pub fn usage(message: impl fmt::Display) -> anyhow::Error {
    tag(Status::Usage, anyhow::anyhow!("{message}"))
}

/// `result.status(Status::X)`: tags the error of a result.
pub trait StatusExt<T> {
    /// Tags the error, if any, with `status`.
    fn status(self, status: Status) -> anyhow::Result<T>;
}

impl<T, E: Into<anyhow::Error>> StatusExt<T> for Result<T, E> {
    fn status(self, status: Status) -> anyhow::Result<T> {
        self.map_err(|e| tag(status, e))
    }
}

/// The status of an error: its tag, else what its type says, else [`Status::Failed`].
pub fn status_of(e: &anyhow::Error) -> Status {
    if let Some(t) = e.chain().find_map(|c| c.downcast_ref::<Tagged>()) {
        if t.status == Status::Output && is_broken_pipe(&t.inner) {
            return Status::BrokenPipe;
        }
        return t.status;
    }
    for c in e.chain() {
        if c.is::<exo_profile::ProfileError>() || c.is::<exo_log::LogError>() {
            return Status::BadInput;
        }
        if let Some(d) = c.downcast_ref::<exo_design::error::DesignError>() {
            use exo_design::error::DesignError as D;
            return match d {
                D::Filter(_) | D::Parameter(_) => Status::Usage,
                _ => Status::BadInput,
            };
        }
    }
    Status::Failed
}

fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// The error as one line: each cause after a colon, except a cause whose text the message
/// before it already contains (an OS error that a message quotes is printed once).
pub fn one_line(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for c in e.chain() {
        let part = c.to_string();
        if part.is_empty() || text.contains(&part) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&part);
    }
    text
}

/// Prints an error the one way (`exo: error: …` on stderr) unless it is a broken pipe, and
/// returns its status.
pub fn report(e: &anyhow::Error) -> Status {
    let status = status_of(e);
    if status != Status::BrokenPipe {
        eprintln!("exo: error: {}", one_line(e));
    }
    status
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_os_error_quoted_by_its_message_is_printed_once() {
        let io = std::io::Error::from(std::io::ErrorKind::NotFound);
        let e = anyhow::Error::new(exo_profile::ProfileError::Read {
            path: "/no/p.toml".into(),
            source: io,
        });
        let line = one_line(&e);
        assert_eq!(line.matches("not found").count(), 1, "{line}");
        assert_eq!(status_of(&e), Status::BadInput);
    }

    #[test]
    fn a_tag_wins_over_the_type_and_a_broken_pipe_is_quiet() {
        let e = tag(
            Status::Output,
            std::io::Error::from(std::io::ErrorKind::BrokenPipe),
        );
        assert_eq!(status_of(&e), Status::BrokenPipe);
        let e = tag(
            Status::Output,
            std::io::Error::from(std::io::ErrorKind::StorageFull),
        );
        assert_eq!(status_of(&e), Status::Output);
        assert_eq!(Status::Signal(2).code(), 130);
        assert_eq!(Status::Signal(15).code(), 143);
    }
}
