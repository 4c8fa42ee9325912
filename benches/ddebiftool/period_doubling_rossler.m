% The work of `maglev analyze branch tests/data/rossler.toml --param a
% --range -0.05 0.135 --set c=5.7 --from period-doubling` in DDE-BIFTOOL,
% for the row of `cargo bench --bench speed` beside it: the branch of
% periodic orbits from the Hopf point of Roessler's system (b = 0.2,
% c = 5.7) in a, its stability, the switch at its first period doubling
% (DoublePsol) and the doubled branch continued to a = 0.135.
%
% Run (Octave 7.3 from Debian, a DDE-BIFTOOL checkout in DIR):
%   octave --no-gui -q --eval "ddebiftool='DIR'; run('benches/ddebiftool/period_doubling_rossler.m')"
% Roessler's system is an ODE: DDE-BIFTOOL is given a delay parameter of 0
% that no term uses. Collocation: 40 intervals of degree 4 (DDE-BIFTOOL's
% default for psol branches is 20 x 4; 40 resolves the orbit's spike in z).
addpath([ddebiftool '/ddebiftool'], [ddebiftool '/ddebiftool_extra_psol'], ...
        [ddebiftool '/ddebiftool_utilities'], [ddebiftool '/ddebiftool_extra_nmfm']);
% parameters [a, b, c, tau]
rhs = @(x, p) [-x(2, 1, :) - x(3, 1, :); x(1, 1, :) + p(1)*x(2, 1, :); p(2) + x(3, 1, :).*(x(1, 1, :) - p(3))];
funcs = set_funcs('sys_rhs', rhs, 'sys_tau', @() 4, 'x_vectorized', true);
for run = 1:2   % the first run warms Octave's caches; the second is timed
  tic;
  a0 = 0.001; b = 0.2; c = 5.7;
  z = 2*b/(c + sqrt(c^2 - 4*a0*b));
  [st, suc] = SetupStst(funcs, 'parameter', [a0, b, c, 0], 'x', [a0*z; -z; z], 'contpar', 1, ...
      'step', 0.002, 'min_bound', [1, -0.05], 'max_bound', [1, 0.135], 'max_step', [1, 0.005]);
  st.method.continuation.plot = 0;
  st = br_contn(funcs, st, 20);
  [nunst, dom, triv, st.point] = GetStability(st, 'funcs', funcs);
  ih = find(diff(nunst) == 2, 1);
  [po, suc] = SetupPsol(funcs, st, ih, 'intervals', 40, 'degree', 4, ...
      'max_bound', [1, 0.135], 'max_step', [1, 0.005]);
  po.method.continuation.plot = 0;
  po = br_contn(funcs, po, 200);
  [nunst_po, dom_po, triv_po, po.point] = GetStability(po, 'exclude_trivial', true, 'funcs', funcs);
  ipd = find(diff(nunst_po) == 1, 1);
  [pd, suc] = DoublePsol(funcs, po, ipd);
  pd.method.continuation.plot = 0;
  pd = br_contn(funcs, pd, 200);
  [nunst_pd, dom_pd, triv_pd, pd.point] = GetStability(pd, 'exclude_trivial', true, 'funcs', funcs);
  t = toc;
end
printf('DDE-BIFTOOL Roessler: %.3f s; %d orbits from the Hopf point, the period doubling between a = %.7f and %.7f; %d doubled orbits\n', ...
       t, numel(po.point), po.point(ipd).parameter(1), po.point(ipd + 1).parameter(1), numel(pd.point));
printf('  doubled branch from a = %.7f (period %.6f) to a = %.7f\n', pd.point(1).parameter(1), pd.point(1).period, pd.point(end).parameter(1));
