#[path = "fixtures/plan/reference_domains.rs"]
mod reference_domains;
use hpdc::learn::curriculum::{run, TrainConfig};
use hpdc::library::{KnownConditions, SkillLibrary};
use hpdc::plan::goal_regression_episode;
use reference_domains::*;

#[test]
fn measure() {
    for (name, all) in [
        ("crafting", false),
        ("baking", false),
        ("drawer", false),
        ("random100", false),
        ("random100", true),
    ] {
        let d = reference_domain(name, all);
        let goal = d.goal.clone().unwrap();
        for steps in [100, episode_steps(name)] {
            let (mut ntr, mut len, mut ok, mut gr) = (0.0, 0.0, 0, 0.0);
            for seed in 0..10 {
                let mut cfg = TrainConfig::known_conditions(seed);
                cfg.train_steps = steps;
                let mut m = KnownConditions { domain: &d };
                let out = run(
                    &d,
                    SkillLibrary::from_domain(&d),
                    &mut m,
                    &cfg,
                    &goal,
                    &mut |_| {},
                )
                .unwrap();
                ntr += out.training.episodes as f64;
                len += out.test.executed.len() as f64;
                ok += out.test.reached as usize;
                let g = goal_regression_episode(&d, &goal, seed, 100).unwrap();
                gr += g.executed.len() as f64;
            }
            println!(
                "{} steps={} n_train={:.1} len={:.1} reached={}/10 goalreg={:.1}",
                d.name,
                steps,
                ntr / 10.0,
                len / 10.0,
                ok,
                gr / 10.0
            );
        }
    }
}
