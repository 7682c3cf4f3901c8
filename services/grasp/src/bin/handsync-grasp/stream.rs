//! The re-solve loop: on each new contact set (at most once per period, the tactile rate, of
//! the stream's clock: [`crate::clock`]) run the library's [`PlanStream`] re-solve and publish
//! the plan; when contact messages stop for longer than `stale_after` (wall clock), republish
//! the last plan with `stale = true` once per period.

use std::time::Instant;

use handsync_bus::{Node, Qos, ServiceState};
use handsync_grasp::{GraspPlanner, PlanStream, StreamTime};
use handsync_proto::v1 as pb;

use crate::inputs::Shared;
use crate::settings::Settings;
use crate::wire;

pub async fn run(node: &Node, shared: &Shared, settings: Settings) -> anyhow::Result<()> {
    let publisher = node
        .publisher::<pb::GraspPlan>(&node.keys().grasp_plan(), Qos::Reliable)
        .await?;
    let planner = GraspPlanner::new(settings.planner_config()?)?;
    let mut stream = PlanStream::new(planner, settings.stream);
    let mut last_plan: Option<pb::GraspPlan> = None;
    let mut last_publish: Option<Instant> = None;
    let mut last_replan: Option<StreamTime> = None;
    let clock = shared.clock;
    let mut stale = false;
    let mut detail = String::new();
    loop {
        tokio::select! {
            _ = shared.wake.notified() => {}
            _ = tokio::time::sleep(settings.period) => {}
        }
        if clock.waits_on_wall()
            && let Some(t) = last_publish
        {
            let since = t.elapsed();
            if since < settings.period {
                tokio::time::sleep(settings.period - since).await;
            }
        }
        let now = Instant::now();
        let (snapshot, due) = match shared.inputs.lock() {
            Ok(mut i) => {
                // (a clock that went back, a restarted sim, is due at once)
                let at = clock.now(i.newest);
                let due = last_replan.is_none_or(|t| at < t || at - t >= settings.period);
                let s = i.clone();
                if due {
                    i.new_contacts = false;
                }
                (s, due)
            }
            Err(_) => anyhow::bail!("input state poisoned"),
        };
        let inputs_stopped = snapshot
            .last_contact_message
            .is_none_or(|t| now.duration_since(t) > settings.stream.stale_after);
        if snapshot.new_contacts && due {
            let at = clock.now(snapshot.newest);
            let replan = stream.replan(&snapshot.latest, at);
            last_replan = Some(at);
            for e in &replan.unusable {
                shared.rejects.reject("contact frame", e);
            }
            let mut plan = wire::stream_plan_message(&replan.plan);
            plan.header = clock.plan_header(at);
            publisher.put(plan.clone()).await?;
            last_plan = Some(plan);
            last_publish = Some(now);
            if stale {
                tracing::info!("contact inputs resumed");
                stale = false;
            }
        } else if inputs_stopped && let Some(plan) = &last_plan {
            let mut p = plan.clone();
            p.header = clock.plan_header(clock.now(snapshot.newest));
            p.stale = true;
            publisher.put(p).await?;
            last_publish = Some(now);
            if !stale {
                tracing::warn!(
                    "no contact message for {:?}: republishing the last plan as stale",
                    settings.stream.stale_after
                );
                stale = true;
            }
        }
        let mut d = shared.rejects.summary();
        if stale {
            d = format!("contact inputs stopped; last plan republished as stale. {d}");
        }
        if d != detail {
            node.set_state(
                if stale {
                    ServiceState::Degraded
                } else {
                    ServiceState::Running
                },
                &d,
            );
            detail = d;
        }
    }
}
