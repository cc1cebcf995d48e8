% The thesis' finite-state-automaton model (eq. 3.13-3.22).
% Node values: 0 the dummy destination, 1..K wastes, K+1..K+L collectors; position 0 is the start I.
include "global_cardinality.mzn";
include "table.mzn";
include "regular.mzn";

int: K;
int: L;
int: cap;
int: N = 2 * K + 1;
int: min_length;                        % I, every waste, ceil(K / cap) collector visits
array[1..K] of int: d_start;            % integer-scaled I -> w
int: top;                               % the longest arc
array[int, 1..3] of int: link;          % (3.19): (p, cost, r)
array[int, 1..3] of int: capa;          % (3.21): (load, node, load')
int: ub;                                % branch and bound: only routes cheaper than the incumbent

array[1..N-1] of var 0..K+L: node;
array[0..N-1] of var 0..min(cap, K): load;
array[0..N-1] of var 0..top: cost;
var 0..N-min_length: D;                 % (3.17)

constraint load[0] = 0 /\ cost[N-1] = 0;                                                % (3.13)
constraint node[1] in 1..K /\ cost[0] = d_start[node[1]];
constraint global_cardinality(node, [v | v in 0..K], [D] ++ [1 | v in 1..K]);           % (3.15)
constraint node[N-1-D] > K;                                                             % (3.16)
constraint forall(j in 1..N-2)(table([node[j], cost[j], node[j+1]], link));             % (3.20)
constraint forall(j in 0..N-2)(table([load[j], node[j+1], load[j+1]], capa));           % (3.22)

% Redundant: the word of vertex kinds (1 waste, 2 collector, 3 dummy) is in W+ (C W+)* C D*.
array[1..N-1] of var 1..3: kind = [if node[j] = 0 then 3 elseif node[j] <= K then 1 else 2 endif | j in 1..N-1];
constraint regular(kind, 4, 3, [| 2, 0, 0 | 2, 3, 0 | 2, 0, 4 | 0, 0, 4 |], 1, {3, 4});

var int: obj = sum(cost);                                                               % (3.18)
constraint obj < ub;

solve :: int_search(node, first_fail, indomain_min) minimize obj;                       % min-dom
