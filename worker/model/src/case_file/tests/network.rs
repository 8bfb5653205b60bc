//! `[network]`: count, topologies and monolithic coupling.

use super::*;

#[test]
fn network_and_topology() {
    check(
        &edit("topology = \"ring\"", "topology = \"torus\""),
        5,
        "network.topology",
        &["unknown topology", "grid2d"],
    );
    check(
        &edit("count = 3", "count = 0"),
        4,
        "network.count",
        &["positive integer"],
    );
    check(
        &edit(
            "count = 3\ntopology = \"ring\"",
            "count = 6\ntopology = { grid2d = [2, 2] }",
        ),
        5,
        "network.topology.grid2d",
        &["2 x 2 grid has 4 nodes", "`network.count` is 6"],
    );
    check(
        &edit(
            "topology = \"ring\"",
            "topology = { edges = [[0, 1], [1, 3]] }",
        ),
        5,
        "network.topology.edges[1][1]",
        &["from 0 to 2"],
    );
    check(
        &edit(
            "topology = \"ring\"",
            "topology = { edges = [[0, 1], [0, 1]] }",
        ),
        5,
        "network.topology.edges[1]",
        &["given twice"],
    );
    check(
        &edit("topology = \"ring\"", "topology = { hypercube = 3 }"),
        5,
        "network.topology.hypercube",
        &["exactly one of `grid2d`, `edges`"],
    );
    let e = ok(&edit(
        "topology = \"ring\"",
        "topology = { edges = [[0, 1], [2, 1], [1, 0], [2, 0], [0, 2], [1, 2]] }",
    ));
    assert_eq!(
        e.network.topology,
        Topology::Edges(vec![(0, 1), (2, 1), (1, 0), (2, 0), (0, 2), (1, 2)])
    );
    // Defaults.
    let d = ok(&edit("[network]\ncount = 3\ntopology = \"ring\"\n", ""));
    assert_eq!(
        d.network,
        Network {
            count: 1,
            topology: Topology::Ring
        }
    );
}

/// Internal inputs against the topology's in-degrees, and `unconnected`.
#[test]
fn in_degrees_and_unconnected() {
    // A star's leaves have one in-neighbour, the hub two: unfed inputs need `unconnected`.
    check(
        &edit("topology = \"ring\"", "topology = \"star\""),
        line_of(BASE, "[subsystem]"),
        "subsystem.unconnected",
        &[
            "subsystem 1 has 1 in-neighbour(s)",
            "`unconnected = <number>`",
        ],
    );
    let star = ok(
        &edit("topology = \"ring\"", "topology = \"star\"").replacen(
            "internal_inputs = [\"w1\", \"w2\"]",
            "internal_inputs = [\"w1\", \"w2\"]\nunconnected = 4.5",
            1,
        ),
    );
    assert_eq!(star.subsystem.unconnected, Some(Unconnected::Value(4.5)));
    let free = ok(&edit(
        "internal_inputs = [\"w1\", \"w2\"]",
        "internal_inputs = [\"w1\", \"w2\"]\nunconnected = \"free\"",
    ));
    assert_eq!(free.subsystem.unconnected, Some(Unconnected::Free));
    check(
        &edit(
            "internal_inputs = [\"w1\", \"w2\"]",
            "internal_inputs = [\"w1\", \"w2\"]\nunconnected = \"zero\"",
        ),
        line_of(BASE, "internal_inputs") + 1,
        "subsystem.unconnected",
        &["\"free\""],
    );
    // A star of 4: the hub has 3 in-neighbours, more than 2 groups.
    check(
        &edit(
            "count = 3\ntopology = \"ring\"",
            "count = 4\ntopology = \"star\"",
        ),
        line_of(BASE, "internal_inputs"),
        "subsystem.internal_inputs",
        &["subsystem 0 has 3 in-neighbours"],
    );
    // A complete network of 3 gives each subsystem 2 neighbours: 2 internal inputs fit.
    let c = ok(&edit("topology = \"ring\"", "topology = \"complete\""));
    assert_eq!(c.network.topology, Topology::Complete);
    check(
        &edit(
            "count = 3\ntopology = \"ring\"",
            "count = 4\ntopology = \"complete\"",
        ),
        line_of(BASE, "internal_inputs"),
        "subsystem.internal_inputs",
        &["3 neighbour(s)", "expected 3 internal inputs"],
    );
    check(
        &edit("outputs = [\"x\"]", "outputs = []"),
        line_of(BASE, "internal_inputs"),
        "subsystem.internal_inputs",
        &["`outputs` is empty"],
    );
}

#[test]
fn path_chain_and_periodic_grid() {
    // BASE has two internal inputs (one group per neighbour): a path's ends have one
    // neighbour, a chain's head none, so they need `unconnected`.
    let with = |topology: &str| {
        edit("topology = \"ring\"", topology)
            .replace("noise = {", "unconnected = \"free\"\nnoise = {")
    };
    assert_eq!(
        ok(&with("topology = \"path\"")).network.topology,
        Topology::Path
    );
    assert_eq!(
        ok(&with("topology = \"chain\"")).network.topology,
        Topology::Chain
    );
    let torus = edit(
        "count = 3\ntopology = \"ring\"",
        "count = 9\ntopology = { grid2d = [3, 3], periodic = true }",
    )
    .replace(
        "internal_inputs = [\"w1\", \"w2\"]",
        "internal_inputs = [\"w1\", \"w2\", \"w3\", \"w4\"]",
    );
    assert_eq!(
        ok(&torus).network.topology,
        Topology::Torus { rows: 3, cols: 3 }
    );
    check(
        &edit(
            "count = 3\ntopology = \"ring\"",
            "count = 6\ntopology = { grid2d = [2, 3], periodic = true }",
        ),
        5,
        "network.topology.grid2d",
        &["periodic 2 x 3 grid", "at least 3 rows"],
    );
    check(
        &edit(
            "topology = \"ring\"",
            "topology = { grid2d = [3, 1], periodic = 1 }",
        ),
        5,
        "network.topology.periodic",
        &["`true` or `false`"],
    );
}

/// A case file in a fresh folder beside an edge list, loaded from disk.
fn load_with_edges(case: &str, edges: &str) -> Result<Case, CaseError> {
    let dir = std::env::temp_dir().join(format!(
        "smallgain-edges-{}-{:x}",
        std::process::id(),
        edges.len() * 31 + case.len()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("case.toml"), case).unwrap();
    std::fs::write(dir.join("edges.txt"), edges).unwrap();
    let r = load(&dir.join("case.toml"));
    std::fs::remove_dir_all(&dir).ok();
    r
}

#[test]
fn an_edge_list_file_with_weights_scales_what_is_received() {
    let case = edit(
        "topology = \"ring\"",
        "topology = { edges = \"edges.txt\", undirected = true }",
    )
    .replace("noise = {", "unconnected = \"free\"\nnoise = {");
    // networkx's write_edgelist of a weighted path 0 – 1 – 2.
    let c = load_with_edges(&case, "0 1 {'weight': 0.5}\n1 2 {'weight': 2}\n").unwrap();
    assert_eq!(
        c.network.topology,
        Topology::Edges(vec![(0, 1), (1, 0), (1, 2), (2, 1)])
    );
    // Node 1 receives from 0 (weight 0.5) then 2 (weight 2); nodes 0 and 2 from 1.
    assert_eq!(
        c.heterogeneity.draws.get("edge_weight_1"),
        Some(&Draw::List(vec![0.5, 0.5, 2.0]))
    );
    assert_eq!(
        c.heterogeneity.draws.get("edge_weight_2"),
        Some(&Draw::List(vec![1.0, 2.0, 1.0]))
    );
    let text = &c.subsystem.dynamics_text[0];
    assert!(text.contains("edge_weight_1*w1"), "{text}");
    assert!(text.contains("edge_weight_2*w2"), "{text}");
    // The rewritten text is what a restored case parses: the same tree.
    assert_eq!(
        smallgain_poly::parse_expr(text).unwrap().to_string(),
        c.subsystem.dynamics[0].to_string()
    );
    // Unit weights change nothing.
    let plain = load_with_edges(&case, "0 1\n1 2 1.0\n").unwrap();
    assert!(plain.heterogeneity.draws.is_empty());
    assert!(!plain.subsystem.dynamics_text[0].contains("edge_weight"));
}

#[test]
fn a_bad_edge_list_line_is_located_in_its_file() {
    let case = edit(
        "topology = \"ring\"",
        "topology = { edges = \"edges.txt\" }",
    )
    .replace("noise = {", "unconnected = \"free\"\nnoise = {");
    let e = load_with_edges(&case, "0 1\n# fine\n2 9 0.5\n").unwrap_err();
    let shown = e.to_string();
    assert!(shown.contains("edges.txt:3:3"), "{shown}");
    assert!(shown.contains("from 0 to 2"), "{shown}");
    let e = load_with_edges(&case.replace("edges.txt", "none.txt"), "").unwrap_err();
    assert!(e.to_string().contains("cannot read"), "{e}");
}
