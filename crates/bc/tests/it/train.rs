//! The training recipe on small synthetic datasets: it learns, it stops early, it is deterministic.

use bc::{accuracy, train, Dataset, Recipe, Stop};
use kitchen::Action;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `n` examples of width `dim`, features uniform in [0, 1); the label is the arg-max of the first
/// six features when `learnable`, else drawn at random.
fn synthetic(n: usize, dim: usize, learnable: bool, seed: u64) -> Dataset {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut d = Dataset::new(dim);
    for _ in 0..n {
        let x: Vec<f32> = (0..dim).map(|_| rng.gen::<f32>()).collect();
        let label = if learnable {
            bc::argmax(&x[..6])
        } else {
            rng.gen_range(0..6)
        };
        d.push(&x, Action::ALL[label]).unwrap();
    }
    d
}

#[test]
fn the_recipe_learns_a_learnable_rule() {
    let data = synthetic(3000, 12, true, 1);
    let recipe = Recipe {
        max_epochs: 30,
        ..Recipe::default()
    };
    let t = train(&data, &recipe, 7, |_| {}).unwrap();
    let (_, val) = data.split_validation(0.15);
    assert_eq!((t.train_examples, t.val_examples), (2550, 450));
    let acc = accuracy(&t.model, &val).unwrap();
    assert!(acc > 0.85, "validation accuracy {acc}");
    // The kept weights are the best epoch's: their accuracy is that epoch's report.
    assert!((acc - t.best().val_accuracy).abs() < 1e-9);
    let first = &t.history[0];
    assert!(t.best().val_loss < first.val_loss);
}

#[test]
fn early_stopping_ends_training_on_noise() {
    // Random labels: nothing generalises, the validation loss bottoms out early and the recipe stops
    // 20 epochs after its best epoch, well before the 100-epoch cap.
    let data = synthetic(240, 16, false, 2);
    let mut epochs_seen = 0;
    let t = train(&data, &Recipe::default(), 3, |r| {
        epochs_seen += 1;
        assert_eq!(r.epoch, epochs_seen);
    })
    .unwrap();
    assert_eq!(t.stop, Stop::EarlyStopping);
    assert_eq!(t.history.len(), epochs_seen);
    assert!(t.history.len() < 100, "{} epochs", t.history.len());
    assert_eq!(t.history.len(), t.best_epoch + 20);
    // The plateau rule cut the learning rate along the way (factor 0.1).
    let last = t.history.last().unwrap().learning_rate;
    assert!(last < 1e-3 * 0.5, "learning rate {last}");
    assert!(t.history.iter().all(|r| r.learning_rate <= 1e-3));
}

#[test]
fn same_data_and_seed_give_the_same_bytes() {
    let data = synthetic(400, 96, true, 4);
    let recipe = Recipe {
        max_epochs: 4,
        ..Recipe::default()
    };
    let bytes = |seed| {
        let t = train(&data, &recipe, seed, |_| {}).unwrap();
        bc::onnx(&t.model, &[("coach.test", "1")]).unwrap()
    };
    let a = bytes(11);
    assert_eq!(a, bytes(11));
    assert_ne!(a, bytes(12));
}

#[test]
fn too_little_data_is_an_error_not_a_panic() {
    let data = synthetic(3, 8, true, 5);
    let err = train(&data, &Recipe::default(), 0, |_| {}).unwrap_err();
    assert!(err.to_string().contains("3 examples"), "{err}");
    let mut d = Dataset::new(4);
    assert!(d.push(&[0.0; 3], Action::Stay).is_err());
    assert!(d.push(&[0.0, f32::NAN, 0.0, 0.0], Action::Stay).is_err());
}
