"""The planner a Python user writes: the product of a grid and the task's
automaton as a networkx graph, then Dijkstra.

The same instance as `benches/scale.rs`: an n×n grid of unit cells, a red
wall (column n/2, rows 0 .. 0.9 n) that may not be entered, three targets to
visit; every move between neighbouring cells takes the transition time `d`
the missionc run reports. Product states are (cell, targets visited so far);
Dijkstra on time from (start, none) to any state with all three visited.
The deadlines' costs are left out: this peer is a lower bound on the work a
faithful one does.

Usage: python3 peer.py N D
Prints: states, edges, the arrival time and the seconds taken.
"""

import sys
import time

import networkx as nx


def main():
    n, d = int(sys.argv[1]), float(sys.argv[2])
    t0 = time.perf_counter()
    wall = n // 2
    red = {(wall, j) for j in range(n - n // 10)}
    targets = [(3 * n // 4, n // 10), (n - 1, n - 1), (n // 10, 3 * n // 4)]
    full = (1 << len(targets)) - 1

    def mark(cell, mask):
        for k, t in enumerate(targets):
            if cell == t:
                mask |= 1 << k
        return mask

    g = nx.DiGraph()
    for i in range(n):
        for j in range(n):
            if (i, j) in red:
                continue
            for di, dj in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                a, b = i + di, j + dj
                if not (0 <= a < n and 0 <= b < n) or (a, b) in red:
                    continue
                for mask in range(full + 1):
                    g.add_edge(((i, j), mask), ((a, b), mark((a, b), mask)), weight=d)
    start = ((0, 0), mark((0, 0), 0))
    dist = nx.single_source_dijkstra_path_length(g, start)
    best = min(
        (t for (cell, mask), t in dist.items() if mask == full), default=float("inf")
    )
    print(
        f"peer: {g.number_of_nodes()} states, {g.number_of_edges()} edges, "
        f"arrival {best:.4f}, {time.perf_counter() - t0:.2f} s"
    )


if __name__ == "__main__":
    main()
