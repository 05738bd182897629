//! The streamed trajectory: the same file as the one kept in memory, with
//! bounded memory, nothing half-written, and every row that did not fit
//! counted.

use horizon_arm::{ArmState, Joints};
use horizon_plant_model::recording::QUEUE_ROWS;
use horizon_plant_model::{Plant, PlantConfig, TrajectoryWriter};
use horizon_scenario::experiment;
use horizon_world::ObstacleScript;

fn plant(capacity: usize) -> Plant {
    let s = experiment::load("builtin:safe").unwrap();
    let qd = Joints::from_column_slice(&[0.5, -0.5, 0., 0., 0., 0., 0., 0.]);
    let cfg = PlantConfig { record_capacity: capacity, ..PlantConfig::default() };
    Plant::new(s.arm.clone(), ObstacleScript::from_scenario(&s), ArmState::new(s.task.start.q, qd), cfg)
}

fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("horizon-recording-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn a_streamed_trajectory_is_the_one_kept_in_memory() {
    let dir = scratch("same");
    let steps = QUEUE_ROWS / 2;
    let tau = Joints::from_column_slice(&[0.3, -0.1, 0., 0., 0., 0., 0., 0.]);
    let mut kept = plant(steps + 1);
    let mut streamed = plant(1);
    let (producer, writer) = TrajectoryWriter::spawn(&dir.join("trajectory.csv"), 2).unwrap();
    streamed.stream_to(producer);
    assert!(!dir.join("trajectory.csv").exists(), "only the .partial file while it is written");
    for _ in 0..steps {
        kept.step(Some(&tau), 1e-3);
        streamed.step(Some(&tau), 1e-3);
    }
    assert_eq!(writer.finish().unwrap(), steps as u64 + 1);
    assert_eq!(streamed.stats.dropped_rows, 0);
    kept.write_csv(&dir.join("kept.csv")).unwrap();
    let (a, b) = (
        std::fs::read_to_string(dir.join("kept.csv")).unwrap(),
        std::fs::read_to_string(dir.join("trajectory.csv")).unwrap(),
    );
    assert_eq!(a, b);
    assert!(!dir.join("trajectory.csv.partial").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn rows_that_do_not_fit_are_counted_not_lost_silently() {
    let dir = scratch("full");
    let mut p = plant(1);
    let (producer, writer) = TrajectoryWriter::spawn(&dir.join("trajectory.csv"), 2).unwrap();
    p.stream_to(producer);
    // Far faster than real time: the queue may fill before the writer wakes.
    let steps = 4 * QUEUE_ROWS;
    for _ in 0..steps {
        p.step(Some(&Joints::zeros()), 1e-3);
    }
    let written = writer.finish().unwrap();
    assert_eq!(written + p.stats.dropped_rows, steps as u64 + 1, "every row written or counted");
    assert!(written >= QUEUE_ROWS as u64, "at least a full queue was written");
    let lines = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap().lines().count() as u64;
    assert_eq!(lines, written + 1, "the header and the rows written");
    std::fs::remove_dir_all(&dir).unwrap();
}
