use horizon_arm::{Arm, Ellipse, Joints, Limits, Link, Obstacle, Point};
use horizon_plot::*;

fn arm() -> Arm {
    let l = |length: f64, tau: f64| Link {
        length,
        mass: 1.0,
        inertia: 0.01,
        com: length / 2.0,
        ellipse: Ellipse { center: length / 2.0, a: length * 0.6, b: length * 0.2 },
        q: Limits::new(-3.2, 3.2),
        qd: Limits::new(-10.0, 10.0),
        tau: Limits::new(-tau, tau),
    };
    Arm::new(&[l(0.32, 30.0), l(0.21, 6.0)], 0.0).unwrap()
}

fn tmpdir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("horizon-plot-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn motion_plots_are_complete_svg_files() {
    let arm = arm();
    let t: Vec<f64> = (0..=20).map(|k| k as f64 * 0.1).collect();
    let q: Vec<Joints> =
        t.iter().map(|&t| Joints::from_column_slice(&[t * 0.3, 1.0 - t * 0.2, 0., 0., 0., 0., 0., 0.])).collect();
    let tau: Vec<Joints> =
        t.iter().map(|&t| Joints::from_column_slice(&[10.0 * t.sin(), -2.0, 0., 0., 0., 0., 0., 0.])).collect();
    let m = Motion { t: &t, q: &q, qd: &q, tau: &tau };
    let dir = tmpdir("motion");
    let obstacles = |t: f64| vec![Obstacle::point(0.43, 0.1 * t), Obstacle::round(-0.3, -0.2, 0.03)];
    let reference: Vec<Point> = t.iter().map(|&t| Point::new(0.425, 0.18 - 0.18 * t)).collect();
    joint_plot(&dir.join("joints.svg"), "joints", &arm, &m).unwrap();
    torque_plot(&dir.join("torques.svg"), "torques", &arm, &m).unwrap();
    workspace_plot(
        &dir.join("workspace.svg"),
        "workspace",
        &arm,
        &m,
        &obstacles,
        Some(&reference),
        &[0, 10, 20],
        Some(15),
    )
    .unwrap();
    for f in ["joints.svg", "torques.svg", "workspace.svg"] {
        let s = std::fs::read_to_string(dir.join(f)).unwrap();
        assert!(s.starts_with("<svg") && s.trim_end().ends_with("</svg>"), "{f} is not a complete SVG");
        assert!(s.contains("<polyline") || s.contains("<path"), "{f} has no curves");
    }
    // No temporary files left behind.
    assert!(std::fs::read_dir(&dir).unwrap().all(|e| !e.unwrap().file_name().to_string_lossy().ends_with(".tmp")));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn empty_input_is_an_error_and_writes_nothing() {
    let arm = arm();
    let dir = tmpdir("empty");
    let m = Motion { t: &[], q: &[], qd: &[], tau: &[] };
    assert!(joint_plot(&dir.join("j.svg"), "j", &arm, &m).is_err());
    assert!(latency_plot(&dir.join("l.svg"), "l", &[]).is_err());
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn latency_plot_draws_each_series() {
    let dir = tmpdir("lat");
    let s = LatencySeries {
        label: "state→controller".into(),
        points: vec![(0.0, 2.0), (50.0, 3.0), (99.0, 9.0), (99.9, 40.0)],
    };
    latency_plot(&dir.join("lat.svg"), "hop latency", &[s]).unwrap();
    let svg = std::fs::read_to_string(dir.join("lat.svg")).unwrap();
    assert!(svg.contains("state→controller"));
    std::fs::remove_dir_all(&dir).unwrap();
}
