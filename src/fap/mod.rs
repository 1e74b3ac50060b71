//! FAP streams: frames, the `.fap` text decoder and encoder, timelines.
