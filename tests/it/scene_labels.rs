//! The obstacles' text labels on `/scene/obstacles` stop above 100 obstacles
//! (`scene::LABEL_LIMIT`), read back from the MCAP file as a viewer reads it.

use std::collections::BTreeMap;
use std::path::Path;

use foxglove::messages::SceneUpdate;
use foxglove::Decode;
use nsbsim::run::{run, RunOptions};
use nsbsim::world::World;

/// A one-agent world with `count` point obstacles on a grid 5 m apart, far
/// from the agent, run for 0.05 s into `dir`: every `obstacle/J` entity of
/// `/scene/obstacles` with its texts, and the texts of every other scene topic.
fn obstacle_labels(count: usize, dir: &Path) -> (BTreeMap<String, Vec<String>>, Vec<String>) {
    let mut text = String::from(
        "name = \"labels\"\n[simulation]\nduration = 0.05\n\
         [formation]\npoints = [[0.0, 0.0]]\nvelocity = [1.0, 0.0]\n\
         [[agents]]\nstart = [-50.0, -50.0]\n",
    );
    for j in 0..count {
        let (x, y) = (5.0 * (j % 11) as f64, 5.0 * (j / 11) as f64);
        text += &format!("[[obstacles]]\nshape = \"point\"\nat = [{x:.1}, {y:.1}]\n");
    }
    let world = World::parse(&text, "labels.toml").unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(world.obstacles().len(), count);
    let output = dir.join(format!("labels-{count}.mcap"));
    let opts = RunOptions {
        output: output.clone(),
        ..RunOptions::default()
    };
    run(world, &opts).expect("the log is writable");
    let bytes = std::fs::read(&output).unwrap();
    let (mut obstacles, mut elsewhere) = (BTreeMap::new(), Vec::new());
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if !m.channel.topic.starts_with("/scene") {
            continue;
        }
        let update = SceneUpdate::decode(&*m.data)
            .unwrap_or_else(|e| panic!("{} at {} ns: {e}", m.channel.topic, m.log_time));
        for e in update.entities {
            let texts: Vec<String> = e.texts.into_iter().map(|t| t.text).collect();
            if m.channel.topic == "/scene/obstacles" {
                assert!(
                    obstacles.insert(e.id.clone(), texts).is_none(),
                    "{} sent twice (fixed obstacles are sent once)",
                    e.id
                );
            } else {
                elsewhere.extend(texts);
            }
        }
    }
    (obstacles, elsewhere)
}

#[test]
fn a_hundred_obstacles_are_labelled_and_a_hundred_and_one_are_not() {
    let dir = tempfile::tempdir().unwrap();
    let (small, small_elsewhere) = obstacle_labels(100, dir.path());
    let ids: Vec<String> = (0..100).map(|j| format!("obstacle/{j}")).collect();
    assert_eq!(
        small
            .keys()
            .cloned()
            .collect::<std::collections::BTreeSet<_>>(),
        ids.iter().cloned().collect(),
        "one entity per obstacle"
    );
    for j in 0..100 {
        assert_eq!(
            small[&format!("obstacle/{j}")],
            vec![format!("obstacle {j}")],
            "obstacle {j}'s label"
        );
    }
    // The one agent is labelled, on its own topic.
    assert!(small_elsewhere.contains(&"agent 0".to_string()));
    assert!(!small_elsewhere.iter().any(|t| t.starts_with("obstacle")));

    let (large, large_elsewhere) = obstacle_labels(101, dir.path());
    assert_eq!(large.len(), 101, "one entity per obstacle");
    assert!(large.contains_key("obstacle/100"));
    for (id, texts) in &large {
        assert!(texts.is_empty(), "{id} is labelled above 100: {texts:?}");
    }
    // Nor are the labels moved to another topic; the agent keeps its own.
    assert!(!large_elsewhere.iter().any(|t| t.starts_with("obstacle")));
    assert!(large_elsewhere.contains(&"agent 0".to_string()));
}
