//! The one progress bar of the CLI: on stderr, only when stderr is a terminal (a pipe or a log
//! file gets no bar and no control characters).

use std::io::IsTerminal;

/// A bar of `len` steps drawn with indicatif `template`, or `None` off a terminal.
pub fn bar(len: u64, template: &str) -> Option<indicatif::ProgressBar> {
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::new(len);
    if let Ok(style) = indicatif::ProgressStyle::with_template(template) {
        bar.set_style(style.progress_chars("=> "));
    }
    Some(bar)
}
