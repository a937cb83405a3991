//! The link between the teach loop and a live display on its own thread: snapshots go one way
//! through a one-snapshot mailbox that the loop never waits on (a newer frame replaces one the
//! display has not taken, reusing its buffer), the operator's keys come back the other way.

use super::display::DisplayState;
use crate::frame::Frame;
use std::sync::mpsc::{Receiver, TryRecvError};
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

/// What both ends share: the one-snapshot mailbox and whether the loop has gone.
#[derive(Default)]
struct Mailbox {
    pending: Option<Snapshot>,
    loop_gone: bool,
}

/// The loop's end.
pub struct DisplayLink {
    mailbox: Arc<Mutex<Mailbox>>,
    /// Depth buffers the display is done with, reused so that the loop allocates none.
    spare: Receiver<Vec<u16>>,
    cmd: Receiver<Command>,
    waker: Waker,
    /// Snapshots replaced by a newer one before the display took them.
    pub dropped: usize,
    /// Snapshots the display took (or will take: the one waiting).
    pub sent: usize,
    /// The display went away (window closed): the loop treats it as [`Command::Quit`].
    pub gone: bool,
}

/// The display's end.
pub struct DisplayEnd {
    mailbox: Arc<Mutex<Mailbox>>,
    spare: std::sync::mpsc::Sender<Vec<u16>>,
    pub cmd: std::sync::mpsc::Sender<Command>,
    pub waker: Waker,
}

/// A connected pair.
pub fn channel() -> (DisplayLink, DisplayEnd) {
    let mailbox = Arc::new(Mutex::new(Mailbox::default()));
    let (stx, srx) = std::sync::mpsc::channel();
    let (ctx, crx) = std::sync::mpsc::channel();
    let waker: Waker = Arc::new(Mutex::new(None));
    (
        DisplayLink {
            mailbox: mailbox.clone(),
            spare: srx,
            cmd: crx,
            waker: waker.clone(),
            dropped: 0,
            sent: 0,
            gone: false,
        },
        DisplayEnd {
            mailbox,
            spare: stx,
            cmd: ctx,
            waker,
        },
    )
}

impl DisplayLink {
    /// Puts frame `f` (camera `k`) and `state` in the mailbox, replacing (and counting as
    /// dropped) a snapshot the display has not taken yet, whose depth buffer is reused. Never
    /// waits on the display.
    pub fn offer(&mut self, k: crate::frame::Intrinsics, f: &Frame, state: DisplayState) {
        let Ok(mut m) = self.mailbox.lock() else {
            self.gone = true;
            return;
        };
        let mut depth = match m.pending.take() {
            Some(old) => {
                self.dropped += 1;
                self.sent -= 1;
                old.frame.depth
            }
            None => self.spare.try_recv().unwrap_or_default(),
        };
        depth.clear();
        depth.extend_from_slice(&f.depth);
        m.pending = Some(Snapshot {
            k,
            frame: Frame {
                index: f.index,
                t_ms: f.t_ms,
                width: f.width,
                height: f.height,
                depth,
                bodies: Vec::new(),
            },
            state,
        });
        self.sent += 1;
        drop(m);
        if let Ok(w) = self.waker.lock() {
            if let Some(w) = w.as_ref() {
                w();
            }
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

impl Drop for DisplayLink {
    fn drop(&mut self) {
        if let Ok(mut m) = self.mailbox.lock() {
            m.loop_gone = true;
        }
        if let Ok(w) = self.waker.lock() {
            if let Some(w) = w.as_ref() {
                w();
            }
        }
    }
}

impl DisplayEnd {
    /// The newest snapshot, if one is waiting.
    pub fn take(&self) -> Option<Snapshot> {
        self.mailbox.lock().ok()?.pending.take()
    }

    /// Returns a shown snapshot's depth buffer for the loop to reuse.
    pub fn give_back(&self, s: Snapshot) {
        let _ = self.spare.send(s.frame.depth);
    }

    /// True once the loop has gone and nothing is left to show.
    pub fn ended(&self) -> bool {
        self.mailbox
            .lock()
            .map(|m| m.loop_gone && m.pending.is_none())
            .unwrap_or(true)
    }
}

/// A display on a thread of its own that takes `per_frame` for every snapshot it shows (for
/// tests: a deliberately slow display). Returns the link and the thread, which ends when the
/// link is dropped and reports how many snapshots it showed.
pub fn spawn_sink(per_frame: std::time::Duration) -> (DisplayLink, std::thread::JoinHandle<usize>) {
    let (link, end) = channel();
    let h = std::thread::spawn(move || {
        let mut shown = 0;
        // `end` (its key sender included) lives as long as the sink: no keys, no quit.
        while !end.ended() {
            match end.take() {
                Some(s) => {
                    std::thread::sleep(per_frame);
                    shown += 1;
                    end.give_back(s);
                }
                None => std::thread::sleep(std::time::Duration::from_millis(1)),
            }
        }
        shown
    });
    (link, h)
}
