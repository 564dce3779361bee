//! The terminal explorer: watch, steer and export a live run.
//!
//! The interface only talks to the solver through [`mps::live`]: key presses
//! become [`Command`]s sent at once, and each frame draws the newest
//! [`Snapshot`], so a slow step never holds up a key. Redraws happen at most
//! [`FRAME`] apart and only when a snapshot arrived, a key changed the view,
//! or the terminal was resized.

pub mod keys;
pub mod map;
pub mod panels;
pub mod terminal;
pub mod theme;

use keys::{Action, Controls, action_for};
use map::{ColourMode, View};
use mps::live::{Command, LiveRun, RunState, Snapshot};
use ratatui::Frame;
use ratatui::crossterm::event::{self, Event, KeyEvent};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use theme::Theme;

/// Shortest time between two redraws: 25 frames per second at most.
pub const FRAME: Duration = Duration::from_millis(40);
/// How long the loop waits for input when nothing needs drawing.
const IDLE_POLL: Duration = Duration::from_millis(20);
/// How long quitting waits for the step under way.
const QUIT_WAIT: Duration = Duration::from_secs(10);

/// The interface state: the latest snapshot plus everything local to the view.
pub struct App {
    live: LiveRun,
    snapshot: Option<Arc<Snapshot>>,
    pub view: View,
    pub mode: ColourMode,
    pub theme: Theme,
    pub help: bool,
    /// `None` until the first snapshot says where the run starts.
    pub controls: Option<Controls>,
    /// Something changed since the last frame.
    pub dirty: bool,
    pub quit: bool,
}

impl App {
    pub fn new(live: LiveRun, theme: Theme) -> App {
        App {
            live,
            snapshot: None,
            view: View::default(),
            mode: ColourMode::Kind,
            theme,
            help: false,
            controls: None,
            dirty: true,
            quit: false,
        }
    }

    /// Takes the newest snapshot if there is one; true if it is new.
    pub fn poll_snapshot(&mut self) -> bool {
        let seen = self.snapshot.as_ref().map_or(0, |s| s.generation);
        let Some(newer) = self.live.newer_than(seen) else {
            return false;
        };
        self.controls.get_or_insert(Controls {
            paused: newer.state != RunState::Running,
            recording: newer.recording,
            beta_at: newer.beta_at,
            n0_a2: newer.n0_a2,
        });
        self.snapshot = Some(newer);
        self.dirty = true;
        true
    }

    /// Handles a key: view changes here, everything else sent to the solver.
    pub fn on_key(&mut self, key: KeyEvent) {
        let Some(action) = action_for(key) else {
            return;
        };
        self.dirty = true;
        match action {
            Action::CycleColour => self.mode = self.mode.next(),
            Action::Pan(dx, dy) => self.view.pan(dx, dy),
            Action::ZoomIn => self.view.zoom_by(View::ZOOM_STEP),
            Action::ZoomOut => self.view.zoom_by(1.0 / View::ZOOM_STEP),
            Action::ResetView => self.view = View::default(),
            Action::ToggleHelp => self.help = !self.help,
            Action::Quit => self.quit = true,
            _ => {}
        }
        let Some(controls) = self.controls.as_mut() else {
            return;
        };
        if let Some(command) = controls.command_for(action)
            && command != Command::Quit
        {
            self.live.send(command);
        }
    }

    pub fn draw(&self, frame: &mut Frame) {
        let (Some(snapshot), Some(controls)) = (&self.snapshot, &self.controls) else {
            frame.render_widget("starting the solver…", frame.area());
            return;
        };
        panels::draw(
            frame,
            &panels::Screen {
                snapshot,
                view: &self.view,
                mode: self.mode,
                theme: &self.theme,
                controls,
                help: self.help,
            },
        );
    }

    /// Stops the solver thread; the failure of the run, if it failed.
    pub fn finish(self) -> Option<String> {
        let failure = match self.snapshot.as_ref().map(|s| &s.state) {
            Some(RunState::Failed(why)) => Some(why.clone()),
            _ => None,
        };
        if !self.live.finish(QUIT_WAIT) {
            eprintln!("mps: the solver did not stop within {QUIT_WAIT:?}; leaving it");
        }
        failure
    }
}

/// How an explorer session ended.
#[derive(Debug, PartialEq)]
pub enum Ending {
    /// The user quit; why the run failed, if it did.
    Quit(Option<String>),
    /// A signal: the checkpoint written (the `w` key's message), or why
    /// there is none.
    Interrupted(Result<String, String>),
}

/// Runs the explorer on a started live run until the user quits or `stop`
/// is set (by SIGINT, SIGTERM or SIGHUP: a dropped SSH session), which
/// saves a checkpoint first. The terminal is restored in every case.
pub fn run(live: LiveRun, stop: &AtomicBool) -> std::io::Result<Ending> {
    let mut app = App::new(live, Theme::from_env());
    let mut guard = terminal::TerminalGuard::enter()?;
    let mut last_draw: Option<Instant> = None;
    while !app.quit {
        if stop.load(Ordering::Relaxed) {
            drop(guard);
            return Ok(Ending::Interrupted(app.live.interrupt(QUIT_WAIT)));
        }
        app.poll_snapshot();
        let since = last_draw.map_or(FRAME, |t| t.elapsed());
        if app.dirty && since >= FRAME {
            guard.terminal.draw(|frame| app.draw(frame))?;
            last_draw = Some(Instant::now());
            app.dirty = false;
        }
        let wait = if app.dirty {
            FRAME.saturating_sub(since)
        } else {
            IDLE_POLL
        };
        if event::poll(wait)? {
            match event::read()? {
                Event::Key(key) => app.on_key(key),
                Event::Resize(..) => app.dirty = true,
                _ => {}
            }
        }
    }
    drop(guard);
    Ok(Ending::Quit(app.finish()))
}

#[cfg(test)]
#[path = "screen_tests.rs"]
mod tests;

#[cfg(test)]
#[path = "app_tests.rs"]
mod app_tests;
