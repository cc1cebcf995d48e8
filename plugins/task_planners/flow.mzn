% The thesis' network-flow model (eq. 3.1-3.12), lazy sub-tour cuts given as data.
% Vertices: 0 start I, 1..K wastes, K+1..K+L collectors (the dummy D is the array `z`).


int: K;
int: L;
int: cap;
set of int: W = 1..K;
set of int: C = K+1..K+L;
array[0..K+L, 0..K+L] of int: d;       % integer-scaled distances
int: n_cuts;
array[1..n_cuts] of set of int: cuts;  % S1 of each isolated loop found so far (3.6)
int: ub;                               % branch and bound: only routes cheaper than the incumbent
array[int] of int: order;              % the thesis' search order (3.2.1) as positions in X below

array[W] of var bool: s;               % I -> w
array[W, W] of var bool: e;            % {u, v}, used with u < v only
array[W, C] of var bool: o;            % w -> c
array[C, W] of var bool: i;            % c -> w
array[C] of var bool: z;               % c -> D
array[W] of var 1..min(cap, K): load;  % (3.11)

function var bool: E(int: u, int: v) = if u < v then e[u, v] else e[v, u] endif;

constraint forall(u, v in W where u >= v)(not e[u, v]);
constraint sum(s) = 1 /\ sum(z) = 1;                                                    % (3.1)
constraint forall(c in C)(sum(w in W)(i[c, w]) + z[c] = sum(w in W)(o[w, c]));          % (3.2)
constraint forall(w in W)(
  s[w] + sum(c in C)(i[c, w]) + sum(c in C)(o[w, c]) + sum(u in W where u != w)(E(u, w)) = 2   % (3.3)
  /\ sum(c in C)(o[w, c]) <= 1                                                           % (3.4)
  /\ s[w] + sum(c in C)(i[c, w]) <= 1                                                    % (3.5)
  /\ ((s[w] \/ exists(c in C)(i[c, w])) -> load[w] = 1));                                % (3.8)
constraint forall(u, v in W where u < v)(e[u, v] -> abs(load[u] - load[v]) = 1);        % (3.10)
constraint forall(w, u, v in W where u < v /\ w != u /\ w != v)(
  (E(u, w) /\ E(w, v)) -> load[u] != load[v]);                                           % (3.9)
constraint forall(k in 1..n_cuts)(                                                       % (3.7)
  sum(u, v in W where u < v /\ ((u in cuts[k]) != (v in cuts[k])))(e[u, v])
  + sum(w in W, c in C where (w in cuts[k]) != (c in cuts[k]))(o[w, c] + i[c, w]) >= 1);

var int: obj = sum(w in W)(d[0, w] * s[w]) + sum(u, v in W where u < v)(d[u, v] * e[u, v])
             + sum(w in W, c in C)(d[w, c] * o[w, c] + d[c, w] * i[c, w]);              % (3.12)
constraint obj < ub;

% Every edge variable, in the layout `order` indexes (minizinc_models.flow_layout).
array[int] of var bool: X = s ++ [e[u, v] | u, v in W where u < v] ++ [o[w, c] | w in W, c in C]
                            ++ [i[c, w] | c in C, w in W] ++ z;

% The thesis' search (3.2.1): each edge at 1 first, in the order of cpsat_flow.thesis_flow_order.
solve :: bool_search([X[j] | j in order], input_order, indomain_max, complete) minimize obj;
