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
        &["duplicate edge"],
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
