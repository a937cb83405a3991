//! The link between the teach loop and a live display on its own thread: snapshots go one way
//! through a one-slot channel that the loop never waits on (a full slot drops the frame), the
//! operator's keys come back the other way.

use super::display::DisplayState;
use crate::frame::Frame;
use std::sync::mpsc::{Receiver, SyncSender, TryRecvError, TrySendError};
use std::sync::{Arc, Mutex};

/// One frame for the display: the frame itself and what to show over it.
#[derive(Clone, Debug)]
pub struct Snapshot {
    pub k: crate::frame::Intrinsics,
    pub frame: Frame,
    pub state: DisplayState,
}

/// What the operator asks from the display's keys.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Command {
    /// Space: pause, or resume a pause that came from space (same effect as the gate).
    TogglePause,
    /// `u`: undo the last saved plane.
    Undo,
    /// `q` (or closing the window): stop the teach-in and write what was taught.
    Quit,
}

/// A function the loop calls after handing over a snapshot (wakes the window up).
pub type Waker = Arc<Mutex<Option<Box<dyn Fn() + Send>>>>;

/// The loop's end.
pub struct DisplayLink {
    tx: SyncSender<Snapshot>,
    cmd: Receiver<Command>,
    waker: Waker,
    /// Snapshots dropped because the display was still busy with the one before.
    pub dropped: usize,
    /// Snapshots handed over.
    pub sent: usize,
    /// The display went away (window closed): the loop treats it as [`Command::Quit`].
    pub gone: bool,
}

/// The display's end.
pub struct DisplayEnd {
    pub rx: Receiver<Snapshot>,
    pub cmd: std::sync::mpsc::Sender<Command>,
    pub waker: Waker,
}

/// A connected pair.
pub fn channel() -> (DisplayLink, DisplayEnd) {
    let (tx, rx) = std::sync::mpsc::sync_channel(1);
    let (ctx, crx) = std::sync::mpsc::channel();
    let waker: Waker = Arc::new(Mutex::new(None));
    (
        DisplayLink {
            tx,
            cmd: crx,
            waker: waker.clone(),
            dropped: 0,
            sent: 0,
            gone: false,
        },
        DisplayEnd {
            rx,
            cmd: ctx,
            waker,
        },
    )
}

impl DisplayLink {
    /// Hands `s` over if the display has taken the last one; drops it otherwise. Never waits.
    pub fn offer(&mut self, s: Snapshot) {
        match self.tx.try_send(s) {
            Ok(()) => {
                self.sent += 1;
                if let Ok(w) = self.waker.lock() {
                    if let Some(w) = w.as_ref() {
                        w();
                    }
                }
            }
            Err(TrySendError::Full(_)) => self.dropped += 1,
            Err(TrySendError::Disconnected(_)) => self.gone = true,
        }
    }

    /// The operator's keys since the last call.
    pub fn commands(&mut self) -> Vec<Command> {
        let mut out = Vec::new();
        loop {
            match self.cmd.try_recv() {
                Ok(c) => out.push(c),
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => {
                    if !self.gone {
                        self.gone = true;
                        out.push(Command::Quit);
                    }
                    break;
                }
            }
        }
        out
    }
}

/// A display on a thread of its own that takes `per_frame` for every snapshot it shows (for
/// tests: a deliberately slow display). Returns the link and the thread, which ends when the
/// link is dropped and reports how many snapshots it showed.
pub fn spawn_sink(per_frame: std::time::Duration) -> (DisplayLink, std::thread::JoinHandle<usize>) {
    let (link, end) = channel();
    let h = std::thread::spawn(move || {
        let mut shown = 0;
        let _keys = end.cmd;
        while let Ok(s) = end.rx.recv() {
            std::thread::sleep(per_frame);
            std::hint::black_box(&s);
            shown += 1;
        }
        shown
    });
    (link, h)
}
