//! Progress bars on standard error, drawn from the library's progress reports (hidden when
//! standard error is not a terminal).

use faplay::progress::Progress;

pub struct ProgressBar {
    bar: indicatif::ProgressBar,
}

impl ProgressBar {
    /// A bar that appears with the first report.
    pub fn new(task: &str) -> ProgressBar {
        let bar = indicatif::ProgressBar::hidden();
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} {prefix} [{bar:30}] {pos}/{len} {msg} ({elapsed}, eta {eta})",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar.set_prefix(task.to_string());
        ProgressBar { bar }
    }

    pub fn update(&self, p: Progress) {
        if self.bar.is_hidden() && p.done < p.total {
            self.bar
                .set_draw_target(indicatif::ProgressDrawTarget::stderr());
            self.bar
                .enable_steady_tick(std::time::Duration::from_millis(120));
        }
        self.bar.set_length(p.total);
        self.bar.set_position(p.done);
        self.bar.set_message(p.stage.to_string());
    }

    pub fn finish(self) {
        self.bar.finish_and_clear();
    }
}
