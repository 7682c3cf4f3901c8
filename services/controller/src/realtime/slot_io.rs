//! The loop's [`LoopIo`] over handsync-bus's wait-free slots: the bus side writes joint state
//! and plan (from [`crate::PlanFeed`]) and reads commands and telemetry; the loop side ([`SlotIo`]) does the
//! opposite. Neither side ever waits for the other, and nothing here allocates after
//! [`loop_slots`].

use std::thread::Thread;

use handsync_bus::{SlotReader, SlotWriter, latest_slot};

use crate::control_loop::cycle::LoopIo;
use crate::control_loop::samples::{CommandOut, LoopTelemetry, PlanInput, StateSample};

/// The bus side's ends of the loop's slots.
pub struct BusEnds {
    /// Joint states in (a zenoh callback writes them).
    pub state: SlotWriter<StateSample>,
    /// Plans in (grasp plans, task goals and the built-in approach, from the plan feed).
    pub plan: SlotWriter<PlanInput>,
    /// Commands out (the command publisher reads them).
    pub command: SlotReader<CommandOut>,
    /// Telemetry out.
    pub telemetry: SlotReader<LoopTelemetry>,
}

/// The loop side's ends of the slots: the service's [`LoopIo`].
pub struct SlotIo {
    state: SlotReader<StateSample>,
    plan: SlotReader<PlanInput>,
    command: SlotWriter<CommandOut>,
    telemetry: SlotWriter<LoopTelemetry>,
    publisher: Option<Thread>,
}

/// Creates the four slots (nothing in them yet: [`StateSample::NONE`], [`PlanInput::NONE`],
/// [`CommandOut::IDLE`]).
pub fn loop_slots() -> (BusEnds, SlotIo) {
    let (state_w, state_r) = latest_slot(StateSample::NONE);
    let (plan_w, plan_r) = latest_slot(PlanInput::NONE);
    let (command_w, command_r) = latest_slot(CommandOut::IDLE);
    let (telemetry_w, telemetry_r) = latest_slot(LoopTelemetry::default());
    (
        BusEnds {
            state: state_w,
            plan: plan_w,
            command: command_r,
            telemetry: telemetry_r,
        },
        SlotIo {
            state: state_r,
            plan: plan_r,
            command: command_w,
            telemetry: telemetry_w,
            publisher: None,
        },
    )
}

impl SlotIo {
    /// Unparks `publisher` after each command written (the command publisher thread).
    pub fn wake_after_command(&mut self, publisher: Thread) {
        self.publisher = Some(publisher);
    }

    /// True when the state slot holds a joint state the loop has not read yet.
    pub fn state_is_fresh(&self) -> bool {
        self.state.is_fresh()
    }
}

impl LoopIo for SlotIo {
    fn read_state(&mut self) -> (StateSample, bool) {
        self.state.read()
    }
    fn read_plan(&mut self) -> PlanInput {
        self.plan.read().0
    }
    fn write_command(&mut self, command: &CommandOut) {
        self.command.write(*command);
        if let Some(p) = &self.publisher {
            p.unpark();
        }
    }
    fn write_telemetry(&mut self, telemetry: &LoopTelemetry) {
        self.telemetry.write(*telemetry);
    }
}
