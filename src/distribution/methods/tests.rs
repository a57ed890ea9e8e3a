use super::*;
use crate::config::Config;
use crate::distribution::{Outcome, SolverSettings, TensionDistributor};
use crate::kinematics::{structure_matrix, Pose};
use nalgebra::{Rotation3, Vector3};

fn paper() -> Config {
    Config::load("configs/paper.toml".as_ref(), &[]).unwrap()
}

fn matrix_at(config: &Config, position: Vector3<f64>, rotation: Rotation3<f64>) -> DMatrix<f64> {
    let mut w = DMatrix::zeros(6, config.cable_count());
    let mut g = Vec::new();
    let pose = Pose { position, rotation };
    structure_matrix(&config.routes, &pose, &mut w, &mut g).unwrap();
    w
}

#[test]
fn debug_dykstra() {
    let c = paper();
    let w_mat = matrix_at(
        &c,
        Vector3::new(0.170528, 0.1045, 0.3175),
        Rotation3::identity(),
    );
    let w = Vector6::new(0.0, 0.0, 9.81, 0.0, 0.0, 0.0);
    let mut d = TensionDistributor::new(8, c.limits, SolverSettings::default());
    let mut t = vec![0.0; 8];
    assert_eq!(d.solve(&w_mat, &w, &mut t).outcome, Outcome::Feasible);
    let mut r = Redistributor::new(Distribution::Dykstra, 8, c.limits, None, 1e-6);
    let mut t2 = t.clone();
    println!("{:?}", r.distribute(&w_mat, &w, &mut t2));
    println!("{t:?}\n{t2:?}");
}
