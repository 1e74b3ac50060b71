//! Ctrl-C and SIGTERM: the program's handler sets one flag that the player and sender poll,
//! so every frame already received is written before the program ends.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// The flag Ctrl-C / SIGTERM set (the handler is installed once per process).
pub fn interrupt_flag() -> Arc<AtomicBool> {
    static FLAG: std::sync::OnceLock<Arc<AtomicBool>> = std::sync::OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let f = flag.clone();
        // If another handler is installed already, Ctrl-C keeps its default meaning.
        let _ = ctrlc::set_handler(move || f.store(true, Ordering::SeqCst));
        flag
    })
    .clone()
}
