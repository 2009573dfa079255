//! Undo and redo of everything done to a face: brush strokes, region edits, landmark
//! moves and procedure changes, in bounded memory.

use std::collections::{BTreeMap, VecDeque};
use std::sync::Arc;

use glam::Vec3;

use super::{Procedure, Sculpt};
use crate::anthropometry::Placements;
use crate::regions::{LabelEdit, Landmarks};

/// One undoable command.
#[derive(Clone, Debug)]
pub enum Command {
    /// A brush stroke: the brush displacement of every vertex it moved, before and
    /// after.
    Stroke {
        /// For the undo menu.
        name: String,
        /// `(vertex, old, new)`, one entry per vertex.
        changes: Vec<(u32, Vec3, Vec3)>,
    },
    /// A region edit.
    Labels {
        /// For the undo menu.
        name: String,
        /// The edit.
        edit: LabelEdit,
    },
    /// Landmarks moved, and the regions re-segmented from them.
    Landmarks {
        /// For the undo menu.
        name: String,
        /// The landmarks before.
        before: Landmarks,
        /// The landmarks after.
        after: Landmarks,
        /// The relabelling that came with them.
        edit: LabelEdit,
    },
    /// Anthropometric landmarks placed or moved by hand.
    Placements {
        /// For the undo menu.
        name: String,
        /// The hand-placed landmarks before.
        before: Placements,
        /// The hand-placed landmarks after.
        after: Placements,
    },
    /// A change of the procedure list (added, removed or a parameter edited).
    Procedures {
        /// For the undo menu.
        name: String,
        /// The list before.
        before: Vec<Procedure>,
        /// The list after.
        after: Vec<Procedure>,
    },
}

impl Command {
    /// A stroke from per-dab changes, merged to one entry per vertex (its first old
    /// and last new value).
    pub fn stroke(name: String, changes: Vec<(u32, Vec3, Vec3)>) -> Command {
        let mut merged: BTreeMap<u32, (Vec3, Vec3)> = BTreeMap::new();
        for (v, old, new) in changes {
            merged
                .entry(v)
                .and_modify(|e| e.1 = new)
                .or_insert((old, new));
        }
        Command::Stroke {
            name,
            changes: merged.into_iter().map(|(v, (o, n))| (v, o, n)).collect(),
        }
    }

    /// Joins the next dab of the same stroke into this one. Only appends (a dab per
    /// mouse move must not re-sort the whole stroke): [`History::record`] merges the
    /// entries to one per vertex once the stroke is done.
    pub fn merge(self, next: Command) -> Command {
        match (self, next) {
            (Command::Stroke { name, mut changes }, Command::Stroke { changes: more, .. }) => {
                changes.extend(more);
                Command::Stroke { name, changes }
            }
            (first, _) => first,
        }
    }

    /// Its name, for menus.
    pub fn name(&self) -> &str {
        match self {
            Command::Stroke { name, .. }
            | Command::Labels { name, .. }
            | Command::Landmarks { name, .. }
            | Command::Placements { name, .. }
            | Command::Procedures { name, .. } => name,
        }
    }

    /// Approximate memory it holds, bytes.
    pub fn bytes(&self) -> usize {
        match self {
            Command::Stroke { changes, .. } => {
                changes.len() * std::mem::size_of::<(u32, Vec3, Vec3)>()
            }
            Command::Labels { edit, .. } => edit.len() * 8,
            Command::Landmarks { edit, .. } => edit.len() * 8 + 1024,
            Command::Placements { before, after, .. } => (before.0.len() + after.0.len()) * 32,
            Command::Procedures { before, after, .. } => (before.len() + after.len()) * 256,
        }
    }

    fn is_empty(&self) -> bool {
        match self {
            Command::Stroke { changes, .. } => changes.is_empty(),
            Command::Labels { edit, .. } => edit.is_empty(),
            Command::Landmarks {
                before,
                after,
                edit,
                ..
            } => before == after && edit.is_empty(),
            Command::Placements { before, after, .. } => before == after,
            Command::Procedures { before, after, .. } => before == after,
        }
    }
}

/// The undo and redo stacks. Cloning is cheap: the commands are shared.
#[derive(Clone, Debug)]
pub struct History {
    undo: VecDeque<Arc<Command>>,
    redo: Vec<Arc<Command>>,
    bytes: usize,
    /// Oldest commands are dropped beyond this many bytes.
    pub limit_bytes: usize,
}

impl Default for History {
    fn default() -> History {
        History {
            undo: VecDeque::new(),
            redo: Vec::new(),
            bytes: 0,
            limit_bytes: 256 << 20,
        }
    }
}

impl History {
    /// Records a command that has already been applied (a finished stroke).
    pub fn record(&mut self, command: Command) {
        let command = match command {
            Command::Stroke { name, changes } => Command::stroke(name, changes),
            other => other,
        };
        if command.is_empty() {
            return;
        }
        self.redo.clear();
        self.bytes += command.bytes();
        self.undo.push_back(Arc::new(command));
        while self.bytes > self.limit_bytes && self.undo.len() > 1 {
            if let Some(old) = self.undo.pop_front() {
                self.bytes -= old.bytes();
            }
        }
    }

    /// Applies `command` to `sculpt` and records it.
    pub fn apply(&mut self, sculpt: &mut Sculpt, command: Command) {
        sculpt.apply(&command, true);
        self.record(command);
    }

    /// Sets the procedure list, recorded as one command.
    pub fn set_procedures(&mut self, sculpt: &mut Sculpt, name: &str, procedures: Vec<Procedure>) {
        let command = Command::Procedures {
            name: name.to_string(),
            before: sculpt.procedures().to_vec(),
            after: procedures,
        };
        self.apply(sculpt, command);
    }

    /// Joins the last `n` commands (the dabs of one drag) into one undo step named
    /// `name`. Only commands of one kind join: region edits, or brush strokes; a
    /// mixed tail is left as it is.
    pub fn merge_last(&mut self, n: usize, name: &str) {
        let n = n.min(self.undo.len());
        let tail = self.undo.range(self.undo.len() - n..);
        let labels = tail.clone().all(|c| matches!(**c, Command::Labels { .. }));
        let strokes = tail.clone().all(|c| matches!(**c, Command::Stroke { .. }));
        if n < 2 || !(labels || strokes) {
            return;
        }
        let tail: Vec<Command> = self
            .undo
            .drain(self.undo.len() - n..)
            .map(Arc::unwrap_or_clone)
            .collect();
        let merged = tail.into_iter().reduce(|a, b| match (a, b) {
            (Command::Labels { edit, .. }, Command::Labels { edit: next, .. }) => Command::Labels {
                name: name.to_string(),
                edit: edit.then(next),
            },
            (a, b) => a.merge(b),
        });
        if let Some(command) = merged {
            self.undo.push_back(Arc::new(match command {
                Command::Stroke { changes, .. } => Command::stroke(name.to_string(), changes),
                other => other,
            }));
        }
        self.bytes = self.undo.iter().map(|c| c.bytes()).sum();
    }

    /// Reverts the last command; returns its name.
    pub fn undo(&mut self, sculpt: &mut Sculpt) -> Option<String> {
        let command = self.undo.pop_back()?;
        self.bytes -= command.bytes();
        sculpt.apply(&command, false);
        let name = command.name().to_string();
        self.redo.push(command);
        Some(name)
    }

    /// Re-applies the last undone command; returns its name.
    pub fn redo(&mut self, sculpt: &mut Sculpt) -> Option<String> {
        let command = self.redo.pop()?;
        sculpt.apply(&command, true);
        let name = command.name().to_string();
        self.bytes += command.bytes();
        self.undo.push_back(command);
        Some(name)
    }

    /// Commands that can be undone.
    pub fn undo_len(&self) -> usize {
        self.undo.len()
    }

    /// Commands that can be redone.
    pub fn redo_len(&self) -> usize {
        self.redo.len()
    }

    /// Memory held, bytes.
    pub fn bytes(&self) -> usize {
        self.bytes
    }
}
