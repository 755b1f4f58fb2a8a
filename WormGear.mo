package WormGear "Sun-planet worm gear with direction-dependent meshing efficiency, viscous bearing losses and an optional thermal model"
  extends WormGear.Icons.Package;

  package UsersGuide "User's Guide"
    extends WormGear.Icons.Information;

    class SignConventions "Ports, signs and units"
      extends WormGear.Icons.Information;
      annotation (Documentation(info="<html>
<p>Every rotational port is a flange with an absolute angle <code>phi</code> [rad] and a
cut torque <code>tau</code> [N.m] declared as a flow variable, exactly as in
<code>Modelica.Mechanics.Rotational.Interfaces</code>. The torque of a flange acts
<em>on the gear from outside</em>, so the power entering the gear through a port is
<code>tau*w</code> with <code>w = der(phi)</code>.</p>
<p><img src=\"modelica://WormGear/Resources/Images/sign_convention.png\" alt=\"Ports and positive directions\"/></p>
<table border=\"1\" cellspacing=\"0\" cellpadding=\"3\">
<tr><th>Port</th><th>Angle</th><th>Meaning</th></tr>
<tr><td><code>carrier</code></td><td>phi_C</td><td>planet carrier; in a differential, the case</td></tr>
<tr><td><code>worm</code></td><td>phi_P</td><td>worm (planet) shaft, measured <em>relative to the carrier</em> it is mounted on</td></tr>
<tr><td><code>sun</code></td><td>phi_S</td><td>sun (worm wheel) shaft</td></tr>
<tr><td><code>heatPort</code></td><td>T</td><td>gear temperature; <code>Q_flow</code> &gt; 0 flows into the gear (<code>useHeatPort = true</code>: the default with temperature-dependent efficiency)</td></tr>
</table>
<p>With a right-hand worm (<code>R_WG = +ratio</code>) a positive worm rotation turns the sun
positive; a left-hand worm (<code>R_WG = -ratio</code>) turns it negative. Sun and carrier
share the positive direction.</p>
</html>"));
    end SignConventions;

    class SeedCorrections "Corrections to the block description this package reproduces"
      extends WormGear.Icons.Information;
      annotation (Documentation(info="<html>
<p>The package follows the published description of a planetary sun-planet worm gear block,
whose printed equations lost their minus signs and fraction bars. The formulation implemented
here is the corrected one:</p>
<ul>
<li>Carrier torque: <code>tau_C = -tau_S</code>, not <code>tau_C = tau_S</code>. With the worm
held, the gear turns rigidly with the carrier and must transmit no power; only the minus
sign achieves that.</li>
<li>Ideal torque transfer: <code>tau_S + R_WG*tau_P = 0</code> (power conservation for
every admissible motion).</li>
<li>Gear-to-worm efficiency from geometry: the denominator is
<code>cos(alpha) + k*tan(lambda)</code> (lead angle), as in standard worm gear theory,
not <code>tan(alpha)</code>.</li>
<li>The power-flow indicator is measured on the sun side in the carrier frame,
<code>p = -tau_Sm*(w_S - w_C)</code>: a self-locking gear driven from the sun also takes in
power at the worm, so the worm-side power would point the wrong way.</li>
<li>The mesh law is smooth and event-free and exactly ideal at zero power: it does not
carry a friction torque at <code>p = 0</code>.</li>
</ul>
</html>"));
    end SeedCorrections;

    class WellPosedness "Self-locking and heavy loads: one motion for every parameter set"
      extends WormGear.Icons.Information;
      annotation (Documentation(info="<html>
<p>The mesh law makes the friction torque depend on the torque the mesh carries, through the
mesh power <code>p</code>. With inertia on both sides of a mesh that can leave no consistent
mesh torque, or several (the Painlev&eacute; paradox of friction). The slope of the torque a
mesh passes on, <code>g = d(p*f)/dp</code>, decides: its least value <code>g_min</code> over
all <code>p</code> depends on the efficiencies only
(<a href=\"modelica://WormGear.Functions.meshSlopeMin\">meshSlopeMin</a>); it is negative for
every self-locking gear and for <code>eta_GW</code> below about 0.2.</p>
<ul>
<li><b>Worm drive with inertias</b> (<code>WormGear.FMU.WormDrive</code>): the mesh torque
<code>x</code> solves <code>x*(J_S*f + J_P*R^2) = b</code>, whose left side rises with slope
<code>J_S*g + J_P*R^2</code>. It is unique for every state and input exactly when
<code>J_S*g_min + J_P*ratio^2 &gt; 0</code>, where the bench runs the smooth law; elsewhere
(heavy loads, low back-driving efficiency, self-locking) it runs the law's limit
<code>p_th -&gt; 0</code> with modes: held at rest within the friction band, the worm or the
sun driving with the full efficiencies, and a jam where a sun too heavy to back-drive a
self-locking worm would have to (the bench stops its inertias). No valid set is refused.</li>
<li><b>The gear between inertias of your own</b>
(<code>Components.SunPlanetWormGear</code>): choose <code>meshLaw = Limit</code> where the
connected inertias break the condition above
(<a href=\"modelica://WormGear.Examples.HeavySelfLockingHoist\">HeavySelfLockingHoist</a>).</li>
<li><b>Torsen T-1</b> (massless worms, <code>Components.TorsenT1</code>): the worm coupling
rises along the inertia relation with slope of at least <code>(1 + aL/aR)*g_min</code>.
With <code>g_min &gt; 0</code> the smooth law is used unchanged. Otherwise the differential
uses the law's limit <code>p_th -&gt; 0</code> with stick and slip modes switched by events,
as the Modelica Standard Library's LossyGear does: locked, the axles turn as one and the
friction takes any value in <code>[eta_GW, 1/eta_WG]</code>; slipping, the factors are
<code>1/eta_WG</code> and <code>eta_GW</code> by the direction of each mesh power. A
self-locking differential (<code>eta_GW &lt;= 0</code>) is then a solid axle in drive and
coast; a near-locking one locks below its bias ratio and slips at it above.</li>
</ul>
</html>"));
    end WellPosedness;

    class Linearization "Linearization: A, B, C, D at an operating point"
      extends WormGear.Icons.Information;
      annotation (Documentation(info="<html>
<p>Every equation of the package is differentiable between events, so a Modelica tool
linearizes a model built from it like any other: in OpenModelica
<code>linearize(Model, stopTime=t)</code> simulates to <code>t</code> and writes
<code>linearized_model.mo</code> (OpenModelica 1.16 and later) with the matrices of</p>
<pre>  der(dx) = A*dx + B*du,   dy = C*dx + D*du</pre>
<p>(in Dymola: <code>linearizeModel</code>; the Modelica_LinearSystems2 library takes the
result further). The operating point is where the simulation stands at <code>t</code>; with
<code>stopTime=0</code> it is the start values, as in
<a href=\"modelica://WormGear.Examples.LinearizeWormDrive\">Examples.LinearizeWormDrive</a>.
The inputs of the linear model are the top-level inputs: linearize a
<code>WormGear.FMU</code> twin directly for the columns of its inputs, or bind them in a
model of your own (as the example does) for the state matrix alone.</p>
<p>Two things to know of the gear's physics:</p>
<ul>
<li>The smooth mesh law changes its slope within a few <code>p_th</code> of zero mesh
power: a linearization there is valid only for deviations small against <code>p_th</code>.
Far from it (the worm or the sun clearly drives) the gear acts with the constant efficiency
<code>eta_WG</code> or <code>eta_GW</code>.</li>
<li>A stick/slip Torsen (see <a href=\"modelica://WormGear.UsersGuide.WellPosedness\">Well-posedness</a>)
is linearized in the mode it is in: locked, the slip state is frozen (its row of A is
zero); slipping, the slip decays with <code>-(mu_SC + 2*mu_WC*R^2/(f_L + f_R))/J</code>
for equal axle inertias <code>J</code>.</li>
</ul>
<p>The FMUs provide the exact Jacobians of their derivatives and outputs to an FMI host
(<code>fmi2GetDirectionalDerivative</code>, <code>fmi3GetDirectionalDerivative</code>,
<code>fmi3GetAdjointDerivative</code>), and <code>wormgear linearize</code> builds A, B, C, D
from them, at given states and inputs or at a time of a scenario.</p>
</html>"));
    end Linearization;

    class ReleaseNotes "Release notes"
      extends WormGear.Icons.Information;
      annotation (Documentation(info="<html>
<h4>Version 1.0.0 (2026-12-18)</h4>
<ul>
<li>First release: the sun-planet worm gear with direction-dependent meshing efficiency,
self-locking, viscous bearing losses and an optional thermal model; a Torsen T-1
differential built from two gears, with a stick/slip law for self-locking and high-bias
sets; examples with reference results; FMU interface twins whose structural choices
(friction model, its parameterization, the case drive) stay settable parameters.</li>
<li>Released under the BSD 3-Clause license (<a href=\"modelica://WormGear.UsersGuide.License\">License</a>),
with FMI 2.0 and 3.0 FMUs of the same version. The full history is in CHANGELOG.md of
the project.</li>
</ul>
</html>"));
    end ReleaseNotes;

    class License "BSD 3-Clause License"
      extends WormGear.Icons.Information;
      annotation (Documentation(info="<html>
<p>Copyright &copy; 2026, The WormGear developers<br>All rights reserved.</p>
<p>Redistribution and use in source and binary forms, with or without modification, are
permitted provided that the following conditions are met:</p>
<ol>
<li>Redistributions of source code must retain the above copyright notice, this list of
conditions and the following disclaimer.</li>
<li>Redistributions in binary form must reproduce the above copyright notice, this list of
conditions and the following disclaimer in the documentation and/or other materials
provided with the distribution.</li>
<li>Neither the name of the copyright holder nor the names of its contributors may be used
to endorse or promote products derived from this software without specific prior written
permission.</li>
</ol>
<p>THIS SOFTWARE IS PROVIDED BY THE COPYRIGHT HOLDERS AND CONTRIBUTORS &quot;AS IS&quot; AND ANY
EXPRESS OR IMPLIED WARRANTIES, INCLUDING, BUT NOT LIMITED TO, THE IMPLIED WARRANTIES OF
MERCHANTABILITY AND FITNESS FOR A PARTICULAR PURPOSE ARE DISCLAIMED. IN NO EVENT SHALL THE
COPYRIGHT HOLDER OR CONTRIBUTORS BE LIABLE FOR ANY DIRECT, INDIRECT, INCIDENTAL, SPECIAL,
EXEMPLARY, OR CONSEQUENTIAL DAMAGES (INCLUDING, BUT NOT LIMITED TO, PROCUREMENT OF
SUBSTITUTE GOODS OR SERVICES; LOSS OF USE, DATA, OR PROFITS; OR BUSINESS INTERRUPTION)
HOWEVER CAUSED AND ON ANY THEORY OF LIABILITY, WHETHER IN CONTRACT, STRICT LIABILITY, OR
TORT (INCLUDING NEGLIGENCE OR OTHERWISE) ARISING IN ANY WAY OUT OF THE USE OF THIS
SOFTWARE, EVEN IF ADVISED OF THE POSSIBILITY OF SUCH DAMAGE.</p>
</html>"));
    end License;
    annotation (Documentation(info="<html>
<p>This package is self-contained: it needs no other library. Its flanges and heat ports are
plug-compatible with those of the Modelica Standard Library, so inertias, sources, sensors
and thermal components of <code>Modelica.Mechanics.Rotational</code> and
<code>Modelica.Thermal.HeatTransfer</code> connect directly to the gear.</p>
<ul>
<li><a href=\"modelica://WormGear.UsersGuide.SignConventions\">Sign conventions</a></li>
<li><a href=\"modelica://WormGear.UsersGuide.SeedCorrections\">Corrections to the seed description</a></li>
<li><a href=\"modelica://WormGear.UsersGuide.WellPosedness\">Self-locking and unique mesh torques</a></li>
<li><a href=\"modelica://WormGear.UsersGuide.Linearization\">Linearization</a></li>
<li><a href=\"modelica://WormGear.Components.SunPlanetWormGear\">The gear: equations and parameters</a></li>
<li><a href=\"modelica://WormGear.UsersGuide.ReleaseNotes\">Release notes</a></li>
<li><a href=\"modelica://WormGear.UsersGuide.License\">License</a></li>
</ul>
</html>"));
  end UsersGuide;

  package Examples "Complete models that show and check the gear"
    extends WormGear.Icons.ExamplesPackage;

    model WormDrivesSun "A constant worm torque accelerates worm and sun inertias (carrier fixed)"
      extends WormGear.Icons.Example;
      parameter Types.Torque tau_0 = 2 "Torque applied to the worm";
      parameter Types.Inertia J_P = 0.001 "Worm inertia";
      parameter Types.Inertia J_S = 0.5 "Sun inertia";
      Components.SunPlanetWormGear gear(ratio=25, eta_WG=0.9, eta_GW=0.7, p_th=1)
        annotation (Placement(transformation(extent={{-10,-10},{10,10}})));
      Components.Fixed fixed annotation (Placement(transformation(extent={{-50,-30},{-30,-10}})));
      Components.Inertia wormInertia(J=J_P) annotation (Placement(transformation(extent={{-10,30},{10,50}})));
      Components.Inertia sunInertia(J=J_S, phi(start=0, fixed=true), w(start=0, fixed=true))
        annotation (Placement(transformation(extent={{30,-10},{50,10}})));
      Sources.ConstantTorque wormTorque(tau_constant=tau_0)
        annotation (Placement(transformation(extent={{-50,30},{-30,50}})));
      Types.AngularAcceleration a_S = sunInertia.a "Sun acceleration";
      Types.Power P_loss = gear.P_loss "Dissipated power";
      Types.Energy E_kin = 0.5*J_P*wormInertia.w^2 + 0.5*J_S*sunInertia.w^2 "Kinetic energy";
      Types.Energy W_in(start=0, fixed=true) "Work of the worm torque";
      Types.Energy E_loss(start=0, fixed=true) "Dissipated energy";
      Types.Energy energyError = W_in - E_kin - E_loss "Energy balance residual (zero)";
    equation
      der(W_in) = tau_0*wormInertia.w;
      der(E_loss) = P_loss;
      connect(fixed.flange, gear.carrier) annotation (Line(points={{-40,-20},{-40,0},{-10,0}}));
      connect(wormTorque.flange, wormInertia.flange_a) annotation (Line(points={{-30,40},{-10,40}}));
      connect(wormInertia.flange_b, gear.worm) annotation (Line(points={{10,40},{20,40},{20,20},{0,20},{0,10}}));
      connect(gear.sun, sunInertia.flange_a) annotation (Line(points={{10,0},{30,0}}));
      annotation (experiment(StopTime=1, Interval=0.002, Tolerance=1e-8), Documentation(info="<html>
<p>The worm drives: once the mesh power exceeds a few <code>p_th</code>, the sun accelerates
at the constant rate</p>
<pre>  (J_S + eta_WG*R^2*J_P)*der(w_S) = eta_WG*R_WG*tau_0</pre>
<p><code>energyError</code> checks that the work of the worm torque equals kinetic energy
plus dissipated energy.</p>
</html>"));
    end WormDrivesSun;

    model SunBackDrivesWorm "A constant sun torque back-drives the worm inertia (carrier fixed, eta_GW > 0)"
      extends WormGear.Icons.Example;
      parameter Types.Torque tau_0 = 20 "Torque applied to the sun";
      parameter Types.Inertia J_P = 0.001 "Worm inertia";
      parameter Types.Inertia J_S = 0.5 "Sun inertia";
      Components.SunPlanetWormGear gear(ratio=25, eta_WG=0.9, eta_GW=0.7, p_th=1)
        annotation (Placement(transformation(extent={{-10,-10},{10,10}})));
      Components.Fixed fixed annotation (Placement(transformation(extent={{-50,-30},{-30,-10}})));
      Components.Inertia wormInertia(J=J_P) annotation (Placement(transformation(extent={{-10,30},{10,50}})));
      Components.Inertia sunInertia(J=J_S, phi(start=0, fixed=true), w(start=0, fixed=true))
        annotation (Placement(transformation(extent={{30,-10},{50,10}})));
      Sources.ConstantTorque sunTorque(tau_constant=tau_0)
        annotation (Placement(transformation(extent={{80,-10},{60,10}})));
      Types.AngularAcceleration a_S = sunInertia.a "Sun acceleration";
      Types.Power P_loss = gear.P_loss "Dissipated power";
      Types.Energy E_kin = 0.5*J_P*wormInertia.w^2 + 0.5*J_S*sunInertia.w^2 "Kinetic energy";
      Types.Energy W_in(start=0, fixed=true) "Work of the sun torque";
      Types.Energy E_loss(start=0, fixed=true) "Dissipated energy";
      Types.Energy energyError = W_in - E_kin - E_loss "Energy balance residual (zero)";
    equation
      der(W_in) = tau_0*sunInertia.w;
      der(E_loss) = P_loss;
      connect(fixed.flange, gear.carrier) annotation (Line(points={{-40,-20},{-40,0},{-10,0}}));
      connect(wormInertia.flange_b, gear.worm) annotation (Line(points={{10,40},{20,40},{20,20},{0,20},{0,10}}));
      connect(gear.sun, sunInertia.flange_a) annotation (Line(points={{10,0},{30,0}}));
      connect(sunTorque.flange, sunInertia.flange_b) annotation (Line(points={{60,0},{50,0}}));
      annotation (experiment(StopTime=1, Interval=0.002, Tolerance=1e-8), Documentation(info="<html>
<p>The sun drives the worm. With <code>0 &lt; eta_GW</code> and mesh power beyond a few
<code>p_th</code> the sun accelerates at the constant rate</p>
<pre>  (J_S + R^2*J_P/eta_GW)*der(w_S) = tau_0</pre>
</html>"));
    end SunBackDrivesWorm;

    model SelfLockingCreep "A self-locking gear (eta_GW < 0) under constant sun torque only creeps"
      extends WormGear.Icons.Example;
      parameter Types.Torque tau_0 = 10 "Torque applied to the sun";
      parameter Types.Inertia J_P = 0.001 "Worm inertia";
      parameter Types.Inertia J_S = 0.5 "Sun inertia";
      Components.SunPlanetWormGear gear(ratio=25, eta_WG=0.45, eta_GW=-0.2, p_th=1)
        annotation (Placement(transformation(extent={{-10,-10},{10,10}})));
      Components.Fixed fixed annotation (Placement(transformation(extent={{-50,-30},{-30,-10}})));
      Components.Inertia wormInertia(J=J_P) annotation (Placement(transformation(extent={{-10,30},{10,50}})));
      Components.Inertia sunInertia(J=J_S, phi(start=0, fixed=true), w(start=0, fixed=true))
        annotation (Placement(transformation(extent={{30,-10},{50,10}})));
      Sources.ConstantTorque sunTorque(tau_constant=tau_0)
        annotation (Placement(transformation(extent={{80,-10},{60,10}})));
      final parameter Types.Power p_star = Functions.lockingPower(gear.eta_WG, gear.eta_GW, gear.p_th)
        "Mesh power at which the mesh factor vanishes";
      final parameter Types.AngularVelocity w_creep = abs(p_star)/abs(tau_0)
        "Creep speed of the sun";
      Types.AngularVelocity w_S = sunInertia.w "Sun speed";
      Real f_mesh = gear.f_mesh "Mesh factor (tends to 0)";
    equation
      connect(fixed.flange, gear.carrier) annotation (Line(points={{-40,-20},{-40,0},{-10,0}}));
      connect(wormInertia.flange_b, gear.worm) annotation (Line(points={{10,40},{20,40},{20,20},{0,20},{0,10}}));
      connect(gear.sun, sunInertia.flange_a) annotation (Line(points={{10,0},{30,0}}));
      connect(sunTorque.flange, sunInertia.flange_b) annotation (Line(points={{60,0},{50,0}}));
      annotation (experiment(StopTime=2, Interval=0.004, Tolerance=1e-8), Documentation(info="<html>
<p>With a negative gear-to-worm efficiency the sun cannot drive the worm. Under a constant
sun torque <code>tau_0</code> the gear settles where the mesh factor <code>f</code> vanishes,
at the creep speed <code>|w_S| = |p*|/|tau_0|</code>, where <code>p*</code>
(<a href=\"modelica://WormGear.Functions.lockingPower\">lockingPower</a>) is proportional to
<code>p_th</code>. It never runs away; as <code>p_th</code> tends to zero the creep stops.</p>
</html>"));
    end SelfLockingCreep;

    model LeftHandThread "The worm drive with a left-hand worm: worm speed and torque change sign"
      extends WormGear.Icons.Example;
      parameter Types.Torque tau_0 = 2 "Magnitude of the worm torque (applied negative)";
      parameter Types.Inertia J_P = 0.001 "Worm inertia";
      parameter Types.Inertia J_S = 0.5 "Sun inertia";
      Components.SunPlanetWormGear gear(ratio=25, threadType=Types.ThreadType.LeftHand,
        eta_WG=0.9, eta_GW=0.7, p_th=1) annotation (Placement(transformation(extent={{-10,-10},{10,10}})));
      Components.Fixed fixed annotation (Placement(transformation(extent={{-50,-30},{-30,-10}})));
      Components.Inertia wormInertia(J=J_P) annotation (Placement(transformation(extent={{-10,30},{10,50}})));
      Components.Inertia sunInertia(J=J_S, phi(start=0, fixed=true), w(start=0, fixed=true))
        annotation (Placement(transformation(extent={{30,-10},{50,10}})));
      Sources.ConstantTorque wormTorque(tau_constant=-tau_0)
        annotation (Placement(transformation(extent={{-50,30},{-30,50}})));
      Types.AngularAcceleration a_S = sunInertia.a "Sun acceleration";
      Types.AngularVelocity w_P = wormInertia.w "Worm speed (negative)";
    equation
      connect(fixed.flange, gear.carrier) annotation (Line(points={{-40,-20},{-40,0},{-10,0}}));
      connect(wormTorque.flange, wormInertia.flange_a) annotation (Line(points={{-30,40},{-10,40}}));
      connect(wormInertia.flange_b, gear.worm) annotation (Line(points={{10,40},{20,40},{20,20},{0,20},{0,10}}));
      connect(gear.sun, sunInertia.flange_a) annotation (Line(points={{10,0},{30,0}}));
      annotation (experiment(StopTime=1, Interval=0.002, Tolerance=1e-8), Documentation(info="<html>
<p>Mirror image of <a href=\"modelica://WormGear.Examples.WormDrivesSun\">WormDrivesSun</a>:
a left-hand worm driven by <code>-tau_0</code> turns the sun exactly as a right-hand worm
driven by <code>+tau_0</code>, with worm speed and worm torque negated.</p>
</html>"));
    end LeftHandThread;

    model ViscousLossesOnly "Spin-down of worm and sun inertias through ideal meshing and viscous bearings"
      extends WormGear.Icons.Example;
      parameter Types.Inertia J_P = 0.001 "Worm inertia";
      parameter Types.Inertia J_S = 0.5 "Sun inertia";
      parameter Types.AngularVelocity w_S0 = 10 "Initial sun speed";
      Components.SunPlanetWormGear gear(ratio=25, frictionModel=Types.FrictionModel.NoMeshingLosses,
        mu_WC=2e-4, mu_SC=0.05) annotation (Placement(transformation(extent={{-10,-10},{10,10}})));
      Components.Fixed fixed annotation (Placement(transformation(extent={{-50,-30},{-30,-10}})));
      Components.Inertia wormInertia(J=J_P) annotation (Placement(transformation(extent={{-10,30},{10,50}})));
      Components.Inertia sunInertia(J=J_S, phi(start=0, fixed=true), w(start=w_S0, fixed=true))
        annotation (Placement(transformation(extent={{30,-10},{50,10}})));
      Types.AngularVelocity w_S = sunInertia.w "Sun speed";
      Types.Power P_loss = gear.P_loss "Dissipated power";
      Types.Energy E_kin = 0.5*J_P*wormInertia.w^2 + 0.5*J_S*sunInertia.w^2 "Kinetic energy";
      Types.Energy E_loss(start=0, fixed=true) "Dissipated energy";
    equation
      der(E_loss) = P_loss;
      connect(fixed.flange, gear.carrier) annotation (Line(points={{-40,-20},{-40,0},{-10,0}}));
      connect(wormInertia.flange_b, gear.worm) annotation (Line(points={{10,40},{20,40},{20,20},{0,20},{0,10}}));
      connect(gear.sun, sunInertia.flange_a) annotation (Line(points={{10,0},{30,0}}));
      annotation (experiment(StopTime=10, Interval=0.02, Tolerance=1e-8), Documentation(info="<html>
<p>No meshing losses, only the viscous bearing terms: the speeds decay exponentially,</p>
<pre>  (J_S + R^2*J_P)*der(w_S) = -(mu_SC + R^2*mu_WC)*w_S</pre>
<p>and the kinetic energy lost equals the dissipated energy.</p>
</html>"));
    end ViscousLossesOnly;

    model ThermalWarmUp "Temperature-dependent efficiency: the gear warms up at a constant operating point and cools to ambient"
      extends WormGear.Icons.Example;
      parameter Types.AngularVelocity w_worm = 100 "Worm speed";
      parameter Types.Torque tau_load = -100 "Torque applied to the sun (a load: negative)";
      parameter Types.ThermalConductance G = 0.5 "Convective conductance to ambient";
      parameter Types.Temperature T_ambient = 293.15 "Ambient temperature";
      Components.SunPlanetWormGear gear(ratio=25,
        frictionModel=Types.FrictionModel.TemperatureDependentEfficiency,
        T_table={253.15, 293.15, 373.15}, eta_WG_table={0.8, 0.9, 0.92},
        eta_GW_table={0.6, 0.75, 0.8}, p_th=1, useThermalMass=true, C_th=500, T_start=293.15)
        annotation (Placement(transformation(extent={{-10,-10},{10,10}})));
      Components.Fixed fixed annotation (Placement(transformation(extent={{-50,-30},{-30,-10}})));
      Sources.ConstantSpeed wormSpeed(w_fixed=w_worm) annotation (Placement(transformation(extent={{-40,30},{-20,50}})));
      Sources.ConstantTorque load(tau_constant=tau_load) annotation (Placement(transformation(extent={{50,-10},{30,10}})));
      Thermal.ThermalConductor convection(G=G) annotation (Placement(transformation(extent={{10,-50},{30,-30}})));
      Thermal.FixedTemperature ambient(T=T_ambient) annotation (Placement(transformation(extent={{60,-50},{40,-30}})));
      Types.Temperature T = gear.T "Gear temperature";
      Types.Power P_loss = gear.P_loss "Dissipated power";
      Types.HeatFlowRate Q_flow = gear.Q_flow "Heat flowing into the gear from ambient";
      Types.Energy E_loss(start=0, fixed=true) "Dissipated energy";
      Types.Energy E_heat(start=0, fixed=true) "Heat received from ambient";
      Types.Energy energyError = gear.C_th*(gear.T - gear.T_start) - E_loss - E_heat
        "Thermal energy balance residual (zero)";
    equation
      der(E_loss) = P_loss;
      der(E_heat) = Q_flow;
      connect(fixed.flange, gear.carrier) annotation (Line(points={{-40,-20},{-40,0},{-10,0}}));
      connect(wormSpeed.flange, gear.worm) annotation (Line(points={{-20,40},{0,40},{0,10}}));
      connect(load.flange, gear.sun) annotation (Line(points={{30,0},{10,0}}));
      connect(gear.heatPort, convection.port_a) annotation (Line(points={{0,-10},{0,-40},{10,-40}}));
      connect(convection.port_b, ambient.port) annotation (Line(points={{30,-40},{40,-40}}));
      annotation (experiment(StopTime=3000, Interval=5, Tolerance=1e-8), Documentation(info="<html>
<p>The worm turns at constant speed against a constant sun load. The dissipated power
heats the gear's own thermal mass <code>C_th</code> (<code>useThermalMass = true</code>;
without it the gear would leave its heat to a capacitor of the user's, as the MSL's parts
do); the efficiencies follow the temperature tables
and the convective link returns heat to ambient:</p>
<pre>  C_th*der(T) = P_loss + Q_flow</pre>
<p>At the start (<code>T = T_ambient</code>, no heat exchange yet) the temperature rises at
<code>P_loss/C_th</code>. <code>energyError</code> checks the energy balance.</p>
</html>"));
    end ThermalWarmUp;

    model TorsenBiasRatio "Torsen T-1 differential: one wheel on ice, the other loaded; torque bias while the axles slip"
      extends WormGear.Icons.Example;
      parameter Types.Torque tau_case = 200 "Torque driving the case";
      parameter Types.Torque tau_left = -10 "Load torque on the left axle (low grip)";
      parameter Types.Torque tau_right = -120 "Load torque on the right axle";
      Components.TorsenT1 differential(ratio=4, eta_WG=0.75, eta_GW=0.5, p_th=1)
        annotation (Placement(transformation(extent={{-10,-10},{10,10}})));
      Components.Inertia caseInertia(J=0.05, phi(start=0, fixed=true), w(start=0, fixed=true))
        annotation (Placement(transformation(extent={{-10,30},{10,50}})));
      Components.Inertia leftAxle(J=1, phi(start=0, fixed=true), w(start=0, fixed=true))
        annotation (Placement(transformation(extent={{-50,-10},{-30,10}})));
      Components.Inertia rightAxle(J=1) annotation (Placement(transformation(extent={{30,-10},{50,10}})));
      Sources.ConstantTorque caseTorque(tau_constant=tau_case) annotation (Placement(transformation(extent={{-50,30},{-30,50}})));
      Sources.ConstantTorque leftLoad(tau_constant=tau_left) annotation (Placement(transformation(extent={{-90,-10},{-70,10}})));
      Sources.ConstantTorque rightLoad(tau_constant=tau_right) annotation (Placement(transformation(extent={{90,-10},{70,10}})));
      Types.AngularVelocity w_d = differential.w_d "Half speed difference (w_L - w_R)/2";
      Real bias_ratio = differential.bias_ratio "Axle torque of the slower axle over the faster";
      final parameter Real bias_ratio_slip = if differential.eta_GW > 0 then 1/(differential.eta_WG*differential.eta_GW) else 0
        "Bias ratio expected while slipping (0: eta_GW <= 0, the differential locks)";
      Types.Power P_loss = differential.P_loss "Dissipated power";
      Types.Energy E_kin = 0.5*(caseInertia.J*caseInertia.w^2 + leftAxle.J*leftAxle.w^2 + rightAxle.J*rightAxle.w^2)
        "Kinetic energy";
      Types.Energy W_in(start=0, fixed=true) "Work of the external torques";
      Types.Energy E_loss(start=0, fixed=true) "Dissipated energy";
      Types.Energy energyError = W_in - E_kin - E_loss "Energy balance residual (zero)";
    equation
      der(W_in) = tau_case*caseInertia.w + tau_left*leftAxle.w + tau_right*rightAxle.w;
      der(E_loss) = P_loss;
      connect(caseTorque.flange, caseInertia.flange_a) annotation (Line(points={{-30,40},{-10,40}}));
      connect(caseInertia.flange_b, differential.carrier) annotation (Line(points={{10,40},{20,40},{20,20},{0,20},{0,10}}));
      connect(leftLoad.flange, leftAxle.flange_a) annotation (Line(points={{-70,0},{-50,0}}));
      connect(leftAxle.flange_b, differential.left) annotation (Line(points={{-30,0},{-10,0}}));
      connect(differential.right, rightAxle.flange_a) annotation (Line(points={{10,0},{30,0}}));
      connect(rightLoad.flange, rightAxle.flange_b) annotation (Line(points={{70,0},{50,0}}));
      annotation (experiment(StopTime=2, Interval=0.004, Tolerance=1e-8), Documentation(info="<html>
<p>The case is driven by a constant torque; the left wheel has little grip, the right one a
large load. The left axle runs faster, the worms turn and the mesh power flows from the
slow side to the fast side. Once the slip power is well above <code>p_th</code>, the axle
torques settle at the bias ratio</p>
<pre>  T_slow/T_fast = 1/(eta_WG*eta_GW)</pre>
<p>With <code>eta_GW &lt;= 0</code> the same differential locks.</p>
</html>"));
    end TorsenBiasRatio;

    model LockedTorsen "A self-locking Torsen T-1 (eta_GW < 0) under split traction: a solid axle in drive and in coast, through torque steps"
      extends WormGear.Icons.Example;
      Components.TorsenT1 differential(ratio=4, eta_WG=0.75, eta_GW=-0.1, p_th=1)
        annotation (Placement(transformation(extent={{-10,-10},{10,10}})));
      Components.Inertia caseInertia(J=0.05, phi(start=0, fixed=true), w(start=0, fixed=true))
        annotation (Placement(transformation(extent={{-10,30},{10,50}})));
      Components.Inertia leftAxle(J=1.2, phi(start=0, fixed=true), w(start=0, fixed=true))
        "Wheel on ice" annotation (Placement(transformation(extent={{-50,-10},{-30,10}})));
      Components.Inertia rightAxle(J=60) "Wheel on asphalt, carrying the vehicle"
        annotation (Placement(transformation(extent={{30,-10},{50,10}})));
      Sources.Torque caseTorque(tau=if time < 1 then 400 else 0) "Drive for 1 s, then coast"
        annotation (Placement(transformation(extent={{-50,30},{-30,50}})));
      Sources.Torque leftLoad(tau=if time < 1.4 then -60 else 20) "Ice: at most 60 N.m; pushed from 1.4 s"
        annotation (Placement(transformation(extent={{-90,-10},{-70,10}})));
      Sources.Torque rightLoad(tau=if time < 0.6 then -50 else -300) "Road load, a brake step at 0.6 s"
        annotation (Placement(transformation(extent={{90,-10},{70,10}})));
      Types.AngularVelocity w_d = differential.w_d "Half speed difference (w_L - w_R)/2: stays 0";
      Real bias_ratio = differential.bias_ratio "Larger over smaller axle torque (negative: opposite signs)";
      Boolean locked = differential.locked "= true, while locked: always";
      Types.Energy E_kin = 0.5*(caseInertia.J*caseInertia.w^2 + leftAxle.J*leftAxle.w^2 + rightAxle.J*rightAxle.w^2)
        "Kinetic energy";
      Types.Energy W_in(start=0, fixed=true) "Work of the external torques";
      Types.Energy E_loss(start=0, fixed=true) "Dissipated energy";
      Types.Energy energyError = W_in - E_kin - E_loss "Energy balance residual (zero)";
    equation
      der(W_in) = caseTorque.tau*caseInertia.w + leftLoad.tau*leftAxle.w + rightLoad.tau*rightAxle.w;
      der(E_loss) = differential.P_loss;
      connect(caseTorque.flange, caseInertia.flange_a) annotation (Line(points={{-30,40},{-10,40}}));
      connect(caseInertia.flange_b, differential.carrier) annotation (Line(points={{10,40},{20,40},{20,20},{0,20},{0,10}}));
      connect(leftLoad.flange, leftAxle.flange_a) annotation (Line(points={{-70,0},{-50,0}}));
      connect(leftAxle.flange_b, differential.left) annotation (Line(points={{-30,0},{-10,0}}));
      connect(differential.right, rightAxle.flange_a) annotation (Line(points={{10,0},{30,0}}));
      connect(rightLoad.flange, rightAxle.flange_b) annotation (Line(points={{70,0},{50,0}}));
      annotation (experiment(StopTime=2, Interval=0.004, Tolerance=1e-8), Documentation(info="<html>
<p>A Torsen T-1 whose worms cannot be driven by their suns (<code>eta_GW = -0.1</code>): no
axle can slip against the other. The case drives both wheels for 1 s, the wheel on ice
taking at most 60 N.m; at 0.6 s a brake step loads the other wheel; at 1 s the drive stops
and the car coasts; at 1.4 s the ice wheel is pushed forward while the other is braked, so
the differential must carry torques of opposite signs. It stays a solid axle throughout
(<code>w_d = 0</code>, <code>locked = true</code>): the smooth mesh law would have no
consistent mesh torque after these steps, so this set uses the stick/slip limit of the law
(see the User's Guide, <a href=\"modelica://WormGear.UsersGuide.WellPosedness\">Well-posedness</a>).</p>
</html>"));
    end LockedTorsen;

    model TorsenSlipAndRelock "A high-bias Torsen T-1 (stick/slip) starts locked, slips while one wheel is on ice, and locks again when the wheel regains grip"
      extends WormGear.Icons.Example;
      Components.TorsenT1 differential(ratio=4, eta_WG=0.75, eta_GW=0.15)
        annotation (Placement(transformation(extent={{-10,-10},{10,10}})));
      Components.Inertia caseInertia(J=0.05, phi(start=0, fixed=true), w(start=0, fixed=true))
        annotation (Placement(transformation(extent={{-10,30},{10,50}})));
      Components.Inertia leftAxle(J=1.2, phi(start=0, fixed=true), w(start=0, fixed=true))
        "Wheel that crosses an ice patch" annotation (Placement(transformation(extent={{-50,-10},{-30,10}})));
      Components.Inertia rightAxle(J=60) "Wheel on asphalt, carrying the vehicle"
        annotation (Placement(transformation(extent={{30,-10},{50,10}})));
      Sources.ConstantTorque caseTorque(tau_constant=400) "Engine torque on the case"
        annotation (Placement(transformation(extent={{-50,30},{-30,50}})));
      Sources.Torque leftLoad(tau=if time < 0.5 then -180 elseif time < 1.2 then -10 else -250)
        "Grip, ice from 0.5 s to 1.2 s, then a grippy patch" annotation (Placement(transformation(extent={{-90,-10},{-70,10}})));
      Sources.ConstantTorque rightLoad(tau_constant=-180) "Road load"
        annotation (Placement(transformation(extent={{90,-10},{70,10}})));
      Types.AngularVelocity w_d = differential.w_d "Half speed difference (w_L - w_R)/2";
      Real bias_ratio = differential.bias_ratio "Slower over faster axle torque while slipping, larger over smaller while locked";
      final parameter Real bias_ratio_slip = 1/(differential.eta_WG*differential.eta_GW)
        "Bias ratio while slipping";
      Boolean locked = differential.locked "= true, while locked";
      Types.Energy E_kin = 0.5*(caseInertia.J*caseInertia.w^2 + leftAxle.J*leftAxle.w^2 + rightAxle.J*rightAxle.w^2)
        "Kinetic energy";
      Types.Energy W_in(start=0, fixed=true) "Work of the external torques";
      Types.Energy E_loss(start=0, fixed=true) "Dissipated energy";
      Types.Energy energyError = W_in - E_kin - E_loss "Energy balance residual (zero)";
    equation
      der(W_in) = caseTorque.tau_constant*caseInertia.w + leftLoad.tau*leftAxle.w + rightLoad.tau_constant*rightAxle.w;
      der(E_loss) = differential.P_loss;
      connect(caseTorque.flange, caseInertia.flange_a) annotation (Line(points={{-30,40},{-10,40}}));
      connect(caseInertia.flange_b, differential.carrier) annotation (Line(points={{10,40},{20,40},{20,20},{0,20},{0,10}}));
      connect(leftLoad.flange, leftAxle.flange_a) annotation (Line(points={{-70,0},{-50,0}}));
      connect(leftAxle.flange_b, differential.left) annotation (Line(points={{-30,0},{-10,0}}));
      connect(differential.right, rightAxle.flange_a) annotation (Line(points={{10,0},{30,0}}));
      connect(rightLoad.flange, rightAxle.flange_b) annotation (Line(points={{70,0},{50,0}}));
      annotation (experiment(StopTime=2, Interval=0.004, Tolerance=1e-8), Documentation(info="<html>
<p>A Torsen T-1 with a high bias ratio (<code>eta_GW = 0.15</code>: <code>T_slow/T_fast =
1/(eta_WG*eta_GW) = 8.9</code>), where the smooth mesh law has no unique mesh torques and the
differential uses its stick/slip limit. The engine drives the case with 400 N.m and both
wheels grip: the differential is locked and the axles turn as one. From 0.5 s the left wheel
is on ice (10 N.m): the right wheel, carrying the vehicle, would need more than 8.9 times the
left torque, so the lock breaks and the left wheel spins up, with the axle torques at the bias
ratio. At 1.2 s the left wheel meets a grippy patch (250 N.m): its slip falls to zero and the
differential locks again, now with the larger torque on the left axle.</p>
<p>An event switches each mode (the lock reserve reaching zero, the slip reaching zero);
<code>energyError</code> checks the energy balance through all of them.</p>
</html>"));
    end TorsenSlipAndRelock;

    model HeavySelfLockingHoist "A 100 kg.m^2 drum on a self-locking worm (limit law): held, lifted, stopped by the worm, lowered, and stopped by a jam"
      extends WormGear.Icons.Example;
      parameter Types.Inertia J_S = 100 "Drum inertia on the sun (a heavy load)";
      parameter Types.Inertia J_P = 0.001 "Worm and motor inertia";
      parameter Types.Torque tau_load = -500 "Load torque on the drum (gravity; lifting is positive)";
      Components.SunPlanetWormGear gear(ratio=25,
        frictionParameterization=Types.FrictionParameterization.FrictionCoefficientAndGeometry,
        lambda=0.05235987755982988, k=0.06, meshLaw=Types.MeshLaw.Limit, jamHandled=true)
        "Lead angle 3 deg, friction 0.06: eta_WG = 0.45, eta_GW = -0.22 (self-locking)"
        annotation (Placement(transformation(extent={{-10,-10},{10,10}})));
      Components.Fixed fixed annotation (Placement(transformation(extent={{-50,-30},{-30,-10}})));
      Components.Inertia wormInertia(J=J_P) annotation (Placement(transformation(extent={{-10,30},{10,50}})));
      Components.Inertia drum(J=J_S, phi(start=0, fixed=true), w(start=0, fixed=true),
        stateSelect=StateSelect.always) annotation (Placement(transformation(extent={{30,-10},{50,10}})));
      Sources.Torque motor(tau=if time < 0.5 then 0 elseif time < 1.5 then 60 elseif time < 2.5 then 0
        elseif time < 3.5 then -6.5 else 0) "Hold, lift, let go, lower (pushing the worm down), let go"
        annotation (Placement(transformation(extent={{-50,30},{-30,50}})));
      Sources.ConstantTorque load(tau_constant=tau_load) annotation (Placement(transformation(extent={{80,-10},{60,10}})));
      Types.AngularVelocity w_S = drum.w "Drum speed";
      Boolean held = gear.held "= true, while the self-locking mesh holds the drum";
      final parameter Types.Efficiency eta_WG = Functions.wormToSunEfficiency(gear.alpha, gear.lambda, gear.k)
        "Worm-to-sun efficiency of the thread";
      final parameter Types.AngularAcceleration a_lift = (tau_load + eta_WG*gear.ratio*60)
        /(J_S + eta_WG*J_P*gear.ratio^2) "Drum acceleration while lifting (closed form)";
      Types.Energy E_kin = 0.5*(J_S*drum.w^2 + J_P*wormInertia.w^2) "Kinetic energy";
      Types.Energy W_in(start=0, fixed=true) "Work of motor and load";
      Types.Energy E_loss(start=0, fixed=true) "Dissipated energy, with the kinetic energy the stops take";
      Types.Energy energyError = W_in - E_kin - E_loss "Energy balance residual (zero)";
    equation
      der(W_in) = motor.tau*wormInertia.w + tau_load*drum.w;
      der(E_loss) = gear.P_loss;
      // the limit law stops the drum where it holds again (the speed back at zero, or a jam):
      // the rigid gear takes the drum's momentum, its kinetic energy is dissipated
      when held then
        reinit(drum.w, 0);
        reinit(E_loss, E_loss + E_kin);
      end when;
      connect(fixed.flange, gear.carrier) annotation (Line(points={{-40,-20},{-40,0},{-10,0}}));
      connect(motor.flange, wormInertia.flange_a) annotation (Line(points={{-30,40},{-10,40}}));
      connect(wormInertia.flange_b, gear.worm) annotation (Line(points={{10,40},{20,40},{20,20},{0,20},{0,10}}));
      connect(gear.sun, drum.flange_a) annotation (Line(points={{10,0},{30,0}}));
      connect(load.flange, drum.flange_b) annotation (Line(points={{60,0},{50,0}}));
      annotation (experiment(StopTime=4, Interval=0.01, Tolerance=1e-8), Documentation(info="<html>
<p>A hoist whose drum (100 kg.m<sup>2</sup>, 500 N.m of load) is far heavier than the worm
reflected through the ratio (<code>J_P*ratio^2 = 0.625 kg.m<sup>2</sup></code>): the smooth mesh
law has no unique mesh torque here, so the gear runs the limit law
(<code>meshLaw = Limit</code>, see <a href=\"modelica://WormGear.UsersGuide.WellPosedness\">Well-posedness</a>).</p>
<ul>
<li>0 to 0.5 s: the self-locking mesh holds the load at rest exactly (<code>held</code>).</li>
<li>0.5 to 1.5 s: 60 N.m on the worm lifts it at <code>a_lift</code>.</li>
<li>From 1.5 s the motor lets go: the worm still drives while the drum slows down, and the
mesh holds the drum where its speed reaches zero.</li>
<li>2.5 to 3.5 s: the motor pushes the worm down with 6.5 N.m, more than the
<code>|eta_GW|*500/25 = 4.4 N.m</code> that releases the hold; the worm leads the drum down.</li>
<li>From 3.5 s the motor lets go again: the drum would now have to drive the self-locking
worm, which a drum this heavy cannot (<code>J_S*eta_GW + J_P*ratio^2 &lt; 0</code>): the mesh
jams and stops the drum at once.</li>
</ul>
<p>A stop takes the drum's momentum through the carrier: this model, which owns the drum,
reinitializes its speed to zero where <code>held</code> becomes true and books the kinetic
energy as dissipated (<code>jamHandled = true</code> on the gear). <code>energyError</code>
checks the energy balance through every mode change.</p>
</html>"));
    end HeavySelfLockingHoist;

    model PowerFlowRegimes "Prescribed worm and carrier motion and sun torque sweep the gear through every power-flow regime"
      extends WormGear.Icons.Example;
      Components.SunPlanetWormGear gear(ratio=25, eta_WG=0.9, eta_GW=0.7, p_th=1,
        mu_WC=1e-3, mu_SC=0.02) annotation (Placement(transformation(extent={{-10,-10},{10,10}})));
      Sources.Speed wormSpeed(w_ref=80*sin(0.5*time)) annotation (Placement(transformation(extent={{-40,30},{-20,50}})));
      Sources.Speed carrierSpeed(w_ref=2 + cos(0.3*time)) annotation (Placement(transformation(extent={{-50,-10},{-30,10}})));
      Sources.Torque sunTorque(tau=30*cos(0.7*time)) annotation (Placement(transformation(extent={{50,-10},{30,10}})));
      Types.Power P_ports = gear.tau_S*gear.w_S + gear.tau_P*gear.w_P + gear.tau_C*gear.w_C
        "Sum of the port powers";
      Types.Power P_loss = gear.P_loss "Dissipated power";
      Types.Power powerError = P_ports - P_loss "Power balance residual (zero)";
      Types.AngularVelocity kinematicError = gear.R_WG*(gear.w_S - gear.w_C) - gear.w_P
        "Kinematic residual (zero)";
    equation
      connect(wormSpeed.flange, gear.worm) annotation (Line(points={{-20,40},{0,40},{0,10}}));
      connect(carrierSpeed.flange, gear.carrier) annotation (Line(points={{-30,0},{-10,0}}));
      connect(sunTorque.flange, gear.sun) annotation (Line(points={{30,0},{10,0}}));
      annotation (experiment(StopTime=20, Interval=0.02, Tolerance=1e-8), Documentation(info="<html>
<p>The worm speed, the carrier speed and the sun torque are prescribed; the mesh power
changes sign several times, so the worm drives, the sun drives and the carrier drives in
turn. The sun speed, the worm and carrier torques and the loss follow in closed form, and
<code>powerError</code> and <code>kinematicError</code> stay at round-off.</p>
</html>"));
    end PowerFlowRegimes;

    model LinearizeWormDrive "The worm drive at an operating point, to linearize: the worm drives a load at w_S0"
      extends WormGear.Icons.Example;
      parameter Types.Torque tau_worm0 = 2 "Worm torque at the operating point";
      parameter Types.Torque tau_load = -10 "Load torque on the sun";
      parameter Types.AngularVelocity w_S0 = 2 "Sun speed at the operating point";
      FMU.WormDrive drive(ratio=25, eta_WG=0.8, eta_GW=0.5, J_P=0.001, J_S=0.5, mu_SC=0.05,
        w_S_start=w_S0, tau_worm=tau_worm0, tau_sun=tau_load, Q_flow=0)
        annotation (Placement(transformation(extent={{-10,-10},{10,10}})));
      Types.AngularAcceleration a_S = drive.a_S "Sun acceleration";
      annotation (experiment(StopTime=1, Interval=0.01, Tolerance=1e-8), Documentation(info="<html>
<p>The operating point of a linearization: the worm drives (mesh power far above
<code>p_th</code>), so the efficiency is <code>eta_WG</code> and the sun obeys</p>
<pre>  (J_S + eta_WG*R^2*J_P)*der(w_S) = eta_WG*R_WG*tau_worm + tau_sun - mu_SC*w_S</pre>
<p>Linearized at the start (in OpenModelica:
<code>linearize(WormGear.Examples.LinearizeWormDrive, stopTime=0)</code>, which writes
<code>linearized_model.mo</code> with A, B, C, D), the speed
state has the eigenvalue <code>-mu_SC/(J_S + eta_WG*R^2*J_P)</code> = -0.05 1/s (time
constant 20 s), and the sun angle integrates the speed. The same matrices of the FMU, with
the inputs' columns: <code>wormgear linearize WormDrive --state w_S=2 --set tau_worm=2
--set tau_sun=-10 --set mu_SC=0.05 --set eta_WG=0.8</code>. For input columns in a Modelica
tool, linearize the twin <code>WormGear.FMU.WormDrive</code>, whose inputs are
top-level.</p>
</html>"));
    end LinearizeWormDrive;
    annotation (Documentation(info="<html><p>Complete models that show the gear and the differential at work. Each has an experiment annotation, a reference result in <code>Resources/Reference</code> and an energy or law check; simulate them as they are.</p></html>"));
  end Examples;

  package Components "The gear, a Torsen T-1 differential, and the few mechanical parts the examples need"
    extends WormGear.Icons.Package;

    model SunPlanetWormGear "Sun-planet worm gear: carrier, worm (planet) and sun, with meshing and viscous losses and an optional thermal model"
      extends WormGear.Interfaces.PartialSunPlanetWormGear(final nTable=size(T_table, 1),
        final limitLaw = meshLaw == Types.MeshLaw.Limit and frictionModel <> Types.FrictionModel.NoMeshingLosses);
      parameter Types.MeshLaw meshLaw = Types.MeshLaw.Smooth
        "Smooth: event-free (unique while J_S*g_min + J_P*ratio^2 > 0 for the connected inertias); Limit: p_th -> 0 with modes, unique for heavy loads"
        annotation (Evaluate=true, Dialog(tab="Meshing losses", group="Mesh law",
        enable=frictionModel <> Types.FrictionModel.NoMeshingLosses));
      parameter Boolean jamHandled = false
        "= true, if the enclosing model stops the connected inertias where held becomes true (reinit); false: a jam of the limit law is an error"
        annotation (Evaluate=true, Dialog(tab="Meshing losses", group="Mesh law", enable=meshLaw == Types.MeshLaw.Limit));
    protected
      Integer jams(start=0, fixed=true) "Jams of the limit law so far";
    equation
      when jammed then
        jams = pre(jams) + 1;
      end when;
      assert(jamHandled or jams == 0, getInstanceName() + ": parameter jamHandled = false, and the limit law jams at t = " + String(time)
        + ": the sun would have to drive the self-locking worm (eta_GW = " + String(eta_GW_eff)
        + "), and the connected inertias are too heavy for that (J_S*eta_GW + J_P*ratio^2 <= 0), so the "
        + "rigid gear must stop them at once, which a gear cannot do to inertias it does not own. "
        + "Keep the worm driving while the load moves, or stop the inertias in the enclosing model "
        + "(reinit their speeds where held becomes true, as Examples.HeavySelfLockingHoist does) and set jamHandled = true.");
      annotation (defaultComponentName="gear", Icon(graphics={Text(extent={{-150,-110},{150,-140}}, textString="ratio=%ratio")}),
        Documentation(info="<html>
<p>A two-degree-of-freedom planetary set of carrier <code>C</code>, worm <code>P</code> (the
planet) and sun <code>S</code>, the sun and the worm meshing as a worm drive. It is the
building block of the Torsen T-1 differential
(<a href=\"modelica://WormGear.Components.TorsenT1\">TorsenT1</a>). The gear has no inertia;
connect inertias to its flanges.</p>
<p><img src=\"modelica://WormGear/Resources/Images/sign_convention.png\" alt=\"Ports and sign conventions\"/></p>

<h4>Signs</h4>
<p>Flange torques act on the gear from outside; the power entering through a port is
<code>tau*w</code>. The worm angle is measured relative to the carrier.
<code>R_WG = +ratio</code> for a right-hand worm, <code>-ratio</code> for a left-hand one.
See <a href=\"modelica://WormGear.UsersGuide.SignConventions\">Sign conventions</a>.</p>

<h4>Equations</h4>
<pre>
  kinematics (exact):  R_WG*(phi_S - phi_C) = phi_P        w_S - w_C = w_P/R_WG
  torques:             tau_P = tau_Pm + mu_WC*w_P
                       tau_S = tau_Sm + mu_SC*(w_S - w_C)
                       tau_C = -tau_S
  mesh power:          p = -tau_Sm*(w_S - w_C)     (p &gt; 0: worm drives, p &lt; 0: sun drives)
  mesh law:            R_WG*tau_Pm = -tau_Sm*f
                       f = 1 + ((A + B)*h + (A - B)*h^2)/2,   h = tanh(4*p/p_th)
                       A = 1/eta_WG - 1,   B = 1 - eta_GW
  loss:                P_loss = p*(f - 1) + mu_SC*(w_S - w_C)^2 + mu_WC*w_P^2  &gt;= 0
  thermal model:       C_th*der(T) = P_loss + Q_flow
</pre>
<p>Far above the threshold (<code>p &gt;&gt; p_th</code>) the worm-driven law
<code>R_WG*tau_Pm = -tau_Sm/eta_WG</code> holds, far below it (<code>p &lt;&lt; -p_th</code>)
the sun-driven law <code>R_WG*tau_Pm = -tau_Sm*eta_GW</code>. At <code>p = 0</code> the
mesh is ideal (<code>f = 1</code>): the efficiency is regularized to unity at zero power,
so there are no events and no friction torque at rest. The dissipation
<code>p*(f - 1)</code> is never negative.</p>

<h4>Which efficiency applies</h4>
<table border=\"1\" cellspacing=\"0\" cellpadding=\"3\">
<tr><th>driving \\ driven</th><th>worm</th><th>sun</th><th>carrier</th></tr>
<tr><td>worm</td><td>-</td><td>eta_WG</td><td>eta_WG</td></tr>
<tr><td>sun</td><td>eta_GW</td><td>-</td><td>no loss</td></tr>
<tr><td>carrier</td><td>eta_GW</td><td>no loss</td><td>-</td></tr>
</table>

<h4>Friction models</h4>
<ul>
<li><code>NoMeshingLosses</code>: <code>f = 1</code>; the viscous terms still act.</li>
<li><code>ConstantEfficiency</code> with <code>FrictionCoefficientAndGeometry</code>:
<pre>  eta_WG = (cos(alpha) - k*tan(lambda))/(cos(alpha) + k/tan(lambda))
  eta_GW = (cos(alpha) - k/tan(lambda))/(cos(alpha) + k*tan(lambda))</pre>
A geometry with <code>eta_WG &lt;= 0</code> is rejected (the worm could not drive);
<code>eta_GW &lt;= 0</code> is a self-locking gear and allowed.</li>
<li><code>ConstantEfficiency</code> with <code>Efficiencies</code>:
<code>0 &lt; eta_WG &lt;= 1</code>, <code>-1 &lt;= eta_GW &lt;= 1</code>.</li>
<li><code>TemperatureDependentEfficiency</code>: <code>eta_WG(T)</code> and
<code>eta_GW(T)</code> interpolated linearly in the tables over <code>T_table</code>
(strictly increasing, the first <code>nTable</code> points used), held constant beyond the
ends. By default this enables the heat port (<code>useHeatPort</code>); connect it to the
parts that set the temperature, or give the gear a thermal mass of its own
(<code>useThermalMass</code>).</li>
</ul>
<p><img src=\"modelica://WormGear/Resources/Images/efficiency.png\" alt=\"Mesh factor and efficiencies\"/></p>

<h4>Self-locking</h4>
<p>With <code>eta_GW &lt; 0</code> the sun cannot drive the worm: a torque on the sun only
makes the gear creep at the mesh power <code>p*</code> where <code>f(p*) = 0</code>
(<a href=\"modelica://WormGear.Functions.lockingPower\">lockingPower</a>), proportional to
<code>p_th</code>. <code>|eta_GW|</code> is the ratio at which a worm torque releases the
train. Choose <code>p_th</code> small compared with the powers of interest but not so small
that the mesh law becomes stiff.</p>
<p><b>A qualitative switch to know.</b> Under the smooth law (the default) a self-locking
gear under a sun torque creeps: about -0.0145 rad/s of sun speed at <code>p_th = 1</code> W for
the example <a href=\"modelica://WormGear.Examples.SelfLockingCreep\">SelfLockingCreep</a>,
where the MSL's <code>LossyGear</code> holds the load at rest. With
<code>meshLaw = Limit</code> the gear holds it at zero speed, as a real self-locking worm
does, and turns only where the worm torque leaves the friction band; heavy loads need that
law anyway (<a href=\"modelica://WormGear.UsersGuide.WellPosedness\">Well-posedness</a>).</p>

<h4>Heat port</h4>
<p>As the MSL's conditional heat ports: <code>useHeatPort = true</code> (the default with
<code>TemperatureDependentEfficiency</code>, settable for every friction model) gives the gear
the port at its temperature <code>T</code>, <code>Q_flow &gt; 0</code> flowing into the gear.
By default the gear has no thermal mass of its own: all the loss leaves through the port,
and the connected parts (an MSL <code>FixedTemperature</code>, a <code>HeatCapacitor</code>
with a fixed start, convection to an ambient) hold the energy and set <code>T</code>; connect
the port. <code>useThermalMass = true</code> gives the gear the thermal mass
<code>C_th*der(T) = P_loss + Q_flow</code>, starting at <code>T_start</code>; an unconnected
port is then adiabatic, and a part that fixes a temperature needs a conductor between it and
the port. With <code>useHeatPort = false</code> the temperature stays <code>T_start</code>
(temperature-dependent efficiencies act there) and the loss leaves the model. See
<a href=\"modelica://WormGear.Interfaces.PartialThermalModel\">PartialThermalModel</a>.</p>

<h4>Literature</h4>
<ul>
<li>G. Niemann, H. Winter: <em>Maschinenelemente</em>, Band III (worm gear efficiency).</li>
<li>Modelica Association: Modelica Standard Library, <code>Mechanics.Rotational</code>
(flange and conditional heat port conventions).</li>
</ul>
</html>"));
    end SunPlanetWormGear;

    model TorsenT1 "Torsen T-1 differential: two sun-planet worm gears on one case, worms coupled 1:1 reversing"
      extends WormGear.Interfaces.PartialTorsenT1(final nTable=size(T_table, 1));
      annotation (defaultComponentName="differential", Documentation(info="<html>
<p>Two <a href=\"modelica://WormGear.Components.SunPlanetWormGear\">sun-planet worm gears</a>
share the case as their carrier. The sun of the left gear drives the left axle, that of the
right gear the right axle. The worms are coupled 1:1 reversing (massless and lossless), so
<code>w_P,right = -w_P,left</code>, both worm torques are equal and</p>
<pre>  w_left + w_right = 2*w_case
  tau_SLm*f_L - tau_SRm*f_R = 2*mu_WC*R^2*w_d          (the worm coupling)</pre>
<p>While the axles slip with slip power well above <code>p_th</code> the torque bias ratio is
<code>T_slow/T_fast = 1/(eta_WG*eta_GW)</code>.</p>
<h4>Two formulations</h4>
<p>Where the smooth mesh law gives unique mesh torques in every state
(<code>slopeMin &gt; 0</code>, see <a href=\"modelica://WormGear.Functions.meshSlopeMin\">meshSlopeMin</a>;
a typical T-1 with <code>eta_GW</code> above about 0.2) the differential uses it as the single
gear does. Below that (high bias ratios and every self-locking set, <code>stickSlip = true</code>)
massless worms leave states with no or several consistent mesh torques, and the differential
uses the limit <code>p_th -&gt; 0</code> of the law: slipping, each gear's factor is
<code>1/eta_WG</code> or <code>eta_GW</code> by the direction of its mesh power; locked
(<code>slipDirection = 0</code>) the axles turn as one and the factors take whatever value in
<code>[eta_GW, 1/eta_WG]</code> balances the worms. The lock holds while
<code>lockReserve &gt;= 0</code>: for torques of equal sign, while the traction ratio stays
below the bias ratio; with <code>eta_GW &lt;= 0</code> always, in drive and in coast. Events
switch the modes. <code>p_th</code> has no effect in this formulation.</p>
<p><b>A qualitative switch to know.</b> The formulation follows from the efficiencies,
where <code>slopeMin</code> crosses 0: at <code>eta_WG = 0.75</code> that is at
<code>eta_GW</code> = 0.189. A sweep of <code>eta_GW</code> (or of the temperature tables)
across it changes the behaviour, not only the numbers: above it the axles creep apart at
low slip powers and nothing locks; below it the differential locks and unlocks by events.
The flag <code>stickSlip</code> says which one a parameter set runs. With the default
<code>mu_WC = 0</code>, <code>ratio</code> and <code>threadType</code> have no effect on the
differential: only the efficiencies set its bias.</p>
<p><code>bias_ratio</code> is the slower axle's torque over the faster one's while slipping,
and the larger over the smaller torque while locked (negative for torques of opposite
signs, 0 if the divisor is 0).</p>
<p>The heat port and the thermal choices are those of the gear, with one temperature
<code>T</code> for the whole differential (and one thermal mass <code>C_th</code> with
<code>useThermalMass = true</code>).</p>
</html>"));
    end TorsenT1;

    model Inertia "One-dimensional rotational inertia"
      parameter Types.Inertia J(min=0, start=1) "Moment of inertia";
      parameter StateSelect stateSelect=StateSelect.default
        "Priority to use phi and w as states" annotation (HideResult=true, Dialog(tab="Advanced"));
      Interfaces.Flange_a flange_a "Left flange" annotation (Placement(transformation(extent={{-110,-10},{-90,10}})));
      Interfaces.Flange_b flange_b "Right flange" annotation (Placement(transformation(extent={{90,-10},{110,10}})));
      Types.Angle phi(stateSelect=stateSelect) "Absolute rotation angle";
      Types.AngularVelocity w(stateSelect=stateSelect) "Absolute angular velocity";
      Types.AngularAcceleration a "Absolute angular acceleration";
    equation
      phi = flange_a.phi;
      phi = flange_b.phi;
      w = der(phi);
      a = der(w);
      J*a = flange_a.tau + flange_b.tau;
      annotation (defaultComponentName="inertia", Icon(graphics={
            Rectangle(extent={{-100,10},{-50,-10}}, fillColor={192,192,192}, fillPattern=FillPattern.Solid),
            Rectangle(extent={{50,10},{100,-10}}, fillColor={192,192,192}, fillPattern=FillPattern.Solid),
            Rectangle(extent={{-50,50},{50,-50}}, fillColor={128,128,128}, fillPattern=FillPattern.Solid),
            Text(extent={{-150,100},{150,60}}, textString="%name", textColor={0,0,255}),
            Text(extent={{-150,-60},{150,-90}}, textString="J=%J")}),
        Documentation(info="<html><p><code>J*der(w) = flange_a.tau + flange_b.tau</code>, plug-compatible with the MSL inertia.</p></html>"));
    end Inertia;

    model Fixed "Flange fixed in the housing at a given angle"
      parameter Types.Angle phi0 = 0 "Fixed angle of the flange";
      Interfaces.Flange_b flange annotation (Placement(transformation(extent={{-10,-10},{10,10}})));
    equation
      flange.phi = phi0;
      annotation (defaultComponentName="fixed", Documentation(info="<html><p>Holds its flange at the angle <code>phi0</code>: the mount of a carrier or a housing. Plug-compatible with <code>Modelica.Mechanics.Rotational.Components.Fixed</code>.</p></html>"),
        Icon(graphics={
            Line(points={{-80,-40},{80,-40}}),
            Line(points={{0,-40},{0,-10}}),
            Line(points={{-80,-40},{-60,-60}}), Line(points={{-40,-40},{-20,-60}}),
            Line(points={{0,-40},{20,-60}}), Line(points={{40,-40},{60,-60}}),
            Text(extent={{-150,-70},{150,-100}}, textString="%name", textColor={0,0,255})}));
    end Fixed;
    annotation (Documentation(info="<html><p>The sun-planet worm gear, the Torsen T-1 differential, and the inertia and mount the examples need. The flanges and heat ports connect to those of the Modelica Standard Library.</p></html>"));
  end Components;

  package Sources "Torque and speed sources"
    extends WormGear.Icons.Package;

    model ConstantTorque "Constant torque acting on the connected flange"
      parameter Types.Torque tau_constant "Torque applied to the connected flange";
      Interfaces.Flange_b flange annotation (Placement(transformation(extent={{90,-10},{110,10}})));
      Types.Torque tau = tau_constant "Torque applied to the connected flange";
    equation
      flange.tau = -tau;
      annotation (defaultComponentName="constantTorque", Documentation(info="<html><p>Applies the torque <code>tau_constant</code> to its flange (a load: negative against the motion).</p></html>"),
        Icon(graphics={Line(points={{-80,-40},{80,-40}}), Line(points={{0,-40},{0,40}}, arrow={Arrow.None,Arrow.Filled}),
            Text(extent={{-150,90},{150,50}}, textString="%name", textColor={0,0,255}),
            Text(extent={{-150,-50},{150,-80}}, textString="%tau_constant")}));
    end ConstantTorque;

    model Torque "Torque given by an input, acting on the connected flange"
      Interfaces.RealInput tau(final quantity="Torque", final unit="N.m") "Torque applied to the connected flange"
        annotation (Placement(transformation(extent={{-140,-20},{-100,20}})));
      Interfaces.Flange_b flange annotation (Placement(transformation(extent={{90,-10},{110,10}})));
    equation
      flange.tau = -tau;
      annotation (defaultComponentName="torque", Documentation(info="<html><p>Applies the torque of its input <code>tau</code> to its flange. Plug-compatible with <code>Modelica.Mechanics.Rotational.Sources.Torque</code> without support.</p></html>"),
        Icon(graphics={Line(points={{-80,-40},{80,-40}}), Line(points={{0,-40},{0,40}}, arrow={Arrow.None,Arrow.Filled}),
            Text(extent={{-150,90},{150,50}}, textString="%name", textColor={0,0,255})}));
    end Torque;

    model ConstantSpeed "Flange turning at a constant speed from angle 0"
      parameter Types.AngularVelocity w_fixed "Speed of the flange";
      Interfaces.Flange_b flange annotation (Placement(transformation(extent={{90,-10},{110,10}})));
      Types.Angle phi(start=0, fixed=true) "Angle of the flange";
      Types.AngularVelocity w = w_fixed "Speed of the flange";
    equation
      phi = flange.phi;
      der(phi) = w;
      annotation (defaultComponentName="constantSpeed", Documentation(info="<html><p>Turns its flange at <code>w_fixed</code> from angle 0. The flange may drive massless parts only (its speed is not differentiated).</p></html>"),
        Icon(graphics={Ellipse(extent={{-60,60},{60,-60}}),
            Text(extent={{-150,100},{150,70}}, textString="%name", textColor={0,0,255}),
            Text(extent={{-150,-70},{150,-100}}, textString="w=%w_fixed")}));
    end ConstantSpeed;

    model Speed "Flange following a speed input, from angle 0 (for massless loads: the input is differentiated if inertias are attached)"
      Interfaces.RealInput w_ref(final quantity="AngularVelocity", final unit="rad/s") "Reference speed"
        annotation (Placement(transformation(extent={{-140,-20},{-100,20}})));
      Interfaces.Flange_b flange annotation (Placement(transformation(extent={{90,-10},{110,10}})));
      Types.Angle phi(start=0, fixed=true) "Angle of the flange";
      Types.AngularVelocity w "Speed of the flange";
    equation
      phi = flange.phi;
      der(phi) = w;
      w = w_ref;
      annotation (defaultComponentName="speed", Documentation(info="<html><p>Turns its flange at the speed of its input <code>w_ref</code> from angle 0. With inertias attached the tool differentiates the input, so it must be smooth.</p></html>"),
        Icon(graphics={Ellipse(extent={{-60,60},{60,-60}}),
            Text(extent={{-150,100},{150,70}}, textString="%name", textColor={0,0,255})}));
    end Speed;
    annotation (Documentation(info="<html><p>Torque and speed sources that act on a flange. Sources with an input take a <code>RealInput</code> connector: connect a <code>Modelica.Blocks</code> signal in a diagram, or bind it with a modifier.</p></html>"));
  end Sources;

  package Thermal "Thermal parts for the heat port"
    extends WormGear.Icons.Package;

    model FixedTemperature "Fixed temperature boundary"
      parameter Types.Temperature T "Boundary temperature";
      Interfaces.HeatPort_b port annotation (Placement(transformation(extent={{90,-10},{110,10}})));
    equation
      port.T = T;
      annotation (defaultComponentName="fixedTemperature", Documentation(info="<html><p>Holds its port at the temperature <code>T</code>; any heat flows.</p></html>"),
        Icon(graphics={Rectangle(extent={{-80,60},{60,-60}}, fillColor={159,159,223}, fillPattern=FillPattern.Solid),
            Text(extent={{-150,100},{150,70}}, textString="%name", textColor={0,0,255}),
            Text(extent={{-150,-70},{150,-100}}, textString="T=%T")}));
    end FixedTemperature;

    model ThermalConductor "Lumped thermal conduction or convection: Q_flow = G*(T_a - T_b)"
      parameter Types.ThermalConductance G "Thermal conductance";
      Interfaces.HeatPort_a port_a annotation (Placement(transformation(extent={{-110,-10},{-90,10}})));
      Interfaces.HeatPort_b port_b annotation (Placement(transformation(extent={{90,-10},{110,10}})));
      Types.HeatFlowRate Q_flow "Heat flow from port_a to port_b";
    equation
      Q_flow = G*(port_a.T - port_b.T);
      port_a.Q_flow = Q_flow;
      port_b.Q_flow = -Q_flow;
      annotation (defaultComponentName="thermalConductor", Documentation(info="<html><p>Lumped conduction or convection between two ports with conductance <code>G</code>: <code>Q_flow = G*(port_a.T - port_b.T)</code>.</p></html>"),
        Icon(graphics={Rectangle(extent={{-90,40},{90,-40}}, fillColor={192,192,192}, fillPattern=FillPattern.Backward),
            Text(extent={{-150,90},{150,50}}, textString="%name", textColor={0,0,255}),
            Text(extent={{-150,-50},{150,-80}}, textString="G=%G")}));
    end ThermalConductor;

    model HeatCapacitor "Lumped thermal mass: C*der(T) = port.Q_flow"
      parameter Types.HeatCapacity C "Heat capacity (C > 0)";
      Types.Temperature T(start=293.15) "Temperature of the mass";
      Interfaces.HeatPort_a port annotation (Placement(transformation(extent={{-10,-110},{10,-90}})));
    equation
      assert(C > 0, getInstanceName() + ": parameter C = " + String(C) + " is out of range: the heat capacity must be > 0.");
      T = port.T;
      C*der(T) = port.Q_flow;
      annotation (defaultComponentName="heatCapacitor", Icon(graphics={
            Ellipse(extent={{-60,60},{60,-60}}, lineColor={191,0,0}, fillColor={255,170,85}, fillPattern=FillPattern.Solid),
            Line(points={{0,-60},{0,-90}}, color={191,0,0}),
            Text(extent={{-150,110},{150,70}}, textString="%name", textColor={0,0,255}),
            Text(extent={{-150,-10},{150,-40}}, textString="C=%C")}),
        Documentation(info="<html><p>A lumped thermal mass, plug-compatible with
<code>Modelica.Thermal.HeatTransfer.Components.HeatCapacitor</code>: the thermal mass of a
gear's housing and oil where the gear has none of its own (<code>useThermalMass = false</code>,
the default). Fix its start with <code>T(start=..., fixed=true)</code>.</p></html>"));
    end HeatCapacitor;

    model PrescribedHeatFlow "Heat flow given by an input, flowing into the connected component"
      Interfaces.RealInput Q_flow(final quantity="Power", final unit="W") "Heat flow into the connected component"
        annotation (Placement(transformation(extent={{-140,-20},{-100,20}})));
      Interfaces.HeatPort_b port annotation (Placement(transformation(extent={{90,-10},{110,10}})));
    equation
      port.Q_flow = -Q_flow;
      annotation (defaultComponentName="prescribedHeatFlow", Documentation(info="<html><p>Sends the heat flow of its input <code>Q_flow</code> into the component connected to its port, at whatever temperature that has.</p></html>"),
        Icon(graphics={Line(points={{-80,0},{80,0}}, color={191,0,0}, arrow={Arrow.None,Arrow.Filled}),
            Text(extent={{-150,60},{150,30}}, textString="%name", textColor={0,0,255})}));
    end PrescribedHeatFlow;
    annotation (Documentation(info="<html><p>The few thermal parts the examples and the FMU twins need, plug-compatible with <code>Modelica.Thermal.HeatTransfer</code>: use the MSL's in your own models.</p></html>"));
  end Thermal;

  package FMU "Twins of the FMUs: the same variable names, units, parameters and defaults"
    extends WormGear.Icons.Package;

    model SunPlanetWormGear "Massless gear: worm and carrier speeds and sun torque in; sun speed, worm and carrier torques, losses and temperature out"
      extends WormGear.Interfaces.PartialGearParameters(
        T_table={253.15, 293.15, 373.15, 393.15, 413.15, 433.15, 453.15, 473.15},
        eta_WG_table={0.8, 0.9, 0.92, 0.92, 0.92, 0.92, 0.92, 0.92},
        eta_GW_table={0.6, 0.75, 0.8, 0.8, 0.8, 0.8, 0.8, 0.8}, nTable=3,
        final useHeatPort=true, final useThermalMass=true, final fixedStartTemperature=true);
      extends BaseClasses.NativeSolverParameters;
      extends WormGear.Icons.FMUTwin;
      input Types.AngularVelocity w_P "Worm speed relative to the carrier";
      input Types.AngularVelocity w_C "Carrier speed";
      input Types.Torque tau_S "Torque acting on the gear at the sun flange";
      input Types.HeatFlowRate Q_flow "Heat flow into the gear through its heat port (temperature-dependent friction only)";
      output Types.AngularVelocity w_S = gear.w_S "Sun speed";
      output Types.Torque tau_P = gear.tau_P "Torque acting on the gear at the worm flange";
      output Types.Torque tau_C = gear.tau_C "Torque acting on the gear at the carrier flange";
      output Types.Power P_loss = gear.P_loss "Dissipated power: meshing plus viscous (>= 0)";
      output Types.Power p_mesh = gear.p_mesh "Mesh power flow indicator p (> 0: worm drives the sun)";
      output Real f_mesh(final unit="1") = gear.f_mesh "Smooth efficiency factor f of the mesh law";
      output Types.Efficiency eta_WG_eff = gear.eta_WG_eff "Worm-to-sun efficiency in effect";
      output Types.Efficiency eta_GW_eff = gear.eta_GW_eff "Sun-to-worm efficiency in effect";
      output Types.Temperature T = gear.T "Gear temperature (constant T_start unless friction is temperature-dependent)";
      output Types.Energy E_loss(start=0, fixed=true) "Dissipated energy, integral of P_loss";
      output Types.Energy E_heat(start=0, fixed=true) "Heat received through the heat port, integral of Q_flow (thermal model only)";

      BaseClasses.SunPlanetWormGear gear(final ratio=ratio, final threadType=threadType,
        final frictionModel=frictionModel, final frictionParameterization=frictionParameterization,
        final alpha=alpha, final lambda=lambda, final k=k, final eta_WG=eta_WG, final eta_GW=eta_GW,
        final T_table=T_table, final eta_WG_table=eta_WG_table, final eta_GW_table=eta_GW_table,
        final nTable=nTable, final p_th=p_th, final mu_WC=mu_WC, final mu_SC=mu_SC,
        final C_th=if temperatureDependent then C_th else 1, final T_start=T_start) annotation (Placement(transformation(extent={{-10,-10},{10,10}})));
    protected
      // the heat port input; without temperature-dependent friction the loss leaves at once, so
      // that T stays T_start (the gear is then given C_th = 1: the FMU checks C_th only where used)
      Thermal.PrescribedHeatFlow heatFlow(Q_flow=if temperatureDependent then Q_flow else -gear.P_loss)
        annotation (Placement(transformation(extent={{-40,-50},{-20,-30}})));
      Sources.Speed wormSpeed(w_ref=w_P) annotation (Placement(transformation(extent={{-40,30},{-20,50}})));
      Sources.Speed carrierSpeed(w_ref=w_C) annotation (Placement(transformation(extent={{-50,-10},{-30,10}})));
      Sources.Torque sunTorque(tau=tau_S) annotation (Placement(transformation(extent={{50,-10},{30,10}})));
    equation
      connect(heatFlow.port, gear.heatPort) annotation (Line(points={{-20,-40},{0,-40},{0,-10}}));
      der(E_loss) = P_loss;
      der(E_heat) = if temperatureDependent then Q_flow else 0;
      connect(wormSpeed.flange, gear.worm) annotation (Line(points={{-20,40},{0,40},{0,10}}));
      connect(carrierSpeed.flange, gear.carrier) annotation (Line(points={{-30,0},{-10,0}}));
      connect(sunTorque.flange, gear.sun) annotation (Line(points={{30,0},{10,0}}));
      // the native FMU's DefaultExperiment, so that an exported twin declares the same
      annotation (defaultComponentName="gearTwin", experiment(StartTime=0, StopTime=1, Interval=0.001, Tolerance=1e-10),
        Documentation(info="<html><p>Interface twin of the FMU
<code>SunPlanetWormGear</code>. The temperature tables hold 8 points of which the first
<code>nTable</code> are used.</p></html>"));
    end SunPlanetWormGear;

    model WormDrive "Worm drive bench: worm and sun inertias on the gear with the carrier fixed, torque inputs on both shafts"
      extends WormGear.Interfaces.PartialGearParameters(
        T_table={253.15, 293.15, 373.15, 393.15, 413.15, 433.15, 453.15, 473.15},
        eta_WG_table={0.8, 0.9, 0.92, 0.92, 0.92, 0.92, 0.92, 0.92},
        eta_GW_table={0.6, 0.75, 0.8, 0.8, 0.8, 0.8, 0.8, 0.8}, nTable=3,
        final useHeatPort=true, final useThermalMass=true, final fixedStartTemperature=true);
      extends BaseClasses.NativeSolverParameters;
      extends WormGear.Icons.FMUTwin;
      parameter Types.Inertia J_P = 0.001 "Worm inertia (J_P > 0)" annotation (Dialog(group="Bench"));
      parameter Types.Inertia J_S = 0.5 "Sun (output shaft) inertia (J_S > 0)" annotation (Dialog(group="Bench"));
      parameter Types.Angle phi_S_start = 0 "Initial sun angle" annotation (Dialog(group="Initialization"));
      parameter Types.AngularVelocity w_S_start = 0 "Initial sun speed" annotation (Dialog(group="Initialization"));
      input Types.Torque tau_worm "Torque applied to the worm shaft (drive)";
      input Types.Torque tau_sun "Torque applied to the sun shaft (load)";
      input Types.HeatFlowRate Q_flow "Heat flow into the gear through its heat port (temperature-dependent friction only)";
      output Types.Angle phi_S = sunInertia.phi "Sun angle";
      output Types.AngularVelocity w_S = sunInertia.w "Sun speed (the limit law sets it to 0 where the gear stops or jams)";
      output Types.Angle phi_P = wormInertia.phi "Worm angle (R_WG*(phi_S - phi_S_start))";
      output Types.AngularVelocity w_P = wormInertia.w "Worm speed";
      output Types.AngularAcceleration a_S = sunInertia.a "Sun angular acceleration";
      output Types.Torque tau_P = gear.tau_P "Torque acting on the gear at the worm flange (from the worm inertia)";
      output Types.Torque tau_S = gear.tau_S "Torque acting on the gear at the sun flange (from the sun inertia)";
      output Types.Torque tau_C = gear.tau_C "Torque acting on the gear at the carrier flange (from the fixed mount)";
      output Types.Power P_loss = gear.P_loss "Dissipated power: meshing plus viscous (>= 0)";
      output Types.Power p_mesh = gear.p_mesh "Mesh power flow indicator p (> 0: worm drives the sun)";
      output Real f_mesh(final unit="1") = gear.f_mesh "Efficiency factor f of the mesh law R_WG*tau_Pm = -tau_Sm*f: smooth law f(p); limit law 1/eta_WG (worm drives), eta_GW (sun drives), or while held the factor the hold needs";
      output Types.Efficiency eta_WG_eff = gear.eta_WG_eff "Worm-to-sun efficiency in effect";
      output Types.Efficiency eta_GW_eff = gear.eta_GW_eff "Sun-to-worm efficiency in effect";
      output Types.Energy E_kin = 0.5*J_P*w_P^2 + 0.5*J_S*w_S^2 "Kinetic energy of both inertias";
      output Types.Temperature T = gear.T "Gear temperature (constant T_start unless friction is temperature-dependent)";
      output Types.Energy E_loss(start=0, fixed=true) "Dissipated energy, integral of P_loss (plus the kinetic energy a stop of the limit law takes)";
      output Types.Energy E_heat(start=0, fixed=true) "Heat received through the heat port, integral of Q_flow (thermal model only)";
      output Types.Energy W_in(start=0, fixed=true) "Work done by tau_worm and tau_sun";
      output Boolean limit_law = gear.limitLaw "True where the mesh law runs in its limit p_th -> 0 with modes (the smooth law's mesh torque is not unique for these inertias and efficiencies: J_S*g_min + J_P*ratio^2 <= 0); false: the smooth law";
      output Boolean held = gear.held "True while the limit law holds the gear at rest (self-locking, or the friction band of the mesh); always false under the smooth law";

      BaseClasses.SunPlanetWormGear gear(final ratio=ratio, final threadType=threadType,
        final frictionModel=frictionModel, final frictionParameterization=frictionParameterization,
        final alpha=alpha, final lambda=lambda, final k=k, final eta_WG=eta_WG, final eta_GW=eta_GW,
        final T_table=T_table, final eta_WG_table=eta_WG_table, final eta_GW_table=eta_GW_table,
        final nTable=nTable, final p_th=p_th, final mu_WC=mu_WC, final mu_SC=mu_SC,
        final C_th=if temperatureDependent then C_th else 1, final T_start=T_start,
        final limitLaw=J_S*gear.slopeMin + J_P*ratio^2 <= 0) annotation (Placement(transformation(extent={{-10,-10},{10,10}})));
    protected
      // the heat port input; without temperature-dependent friction the loss leaves at once, so
      // that T stays T_start (the gear is then given C_th = 1: the FMU checks C_th only where used)
      Thermal.PrescribedHeatFlow heatFlow(Q_flow=if temperatureDependent then Q_flow else -gear.P_loss)
        annotation (Placement(transformation(extent={{-40,-50},{-20,-30}})));
      Components.Fixed fixed(final phi0=phi_S_start) "Carrier mount: at phi_S_start, so that the worm angle starts at 0"
        annotation (Placement(transformation(extent={{-50,-30},{-30,-10}})));
      Components.Inertia wormInertia(final J=J_P) annotation (Placement(transformation(extent={{-10,30},{10,50}})));
      Components.Inertia sunInertia(final J=J_S, phi(start=phi_S_start, fixed=true), w(start=w_S_start, fixed=true),
        final stateSelect=StateSelect.always)
        annotation (Placement(transformation(extent={{30,-10},{50,10}})));
      Sources.Torque wormTorque(tau=tau_worm) annotation (Placement(transformation(extent={{-50,30},{-30,50}})));
      Sources.Torque sunTorque(tau=tau_sun) annotation (Placement(transformation(extent={{80,-10},{60,10}})));
    equation
      connect(heatFlow.port, gear.heatPort) annotation (Line(points={{-20,-40},{0,-40},{0,-10}}));
      assert(J_P > 0, getInstanceName() + ": parameter J_P = " + String(J_P)
        + " is out of range: the worm inertia must be > 0.");
      assert(J_S > 0, getInstanceName() + ": parameter J_S = " + String(J_S)
        + " is out of range: the sun inertia must be > 0.");
      // the limit law stops the drive (the speed back at zero, or a jam): the kinetic energy
      // left is dissipated, as in the FMU
      when held then
        reinit(sunInertia.w, 0);
        reinit(E_loss, E_loss + E_kin);
      end when;
      der(E_loss) = P_loss;
      der(E_heat) = if temperatureDependent then Q_flow else 0;
      der(W_in) = tau_worm*w_P + tau_sun*w_S;
      connect(fixed.flange, gear.carrier) annotation (Line(points={{-40,-20},{-40,0},{-10,0}}));
      connect(wormTorque.flange, wormInertia.flange_a) annotation (Line(points={{-30,40},{-10,40}}));
      connect(wormInertia.flange_b, gear.worm) annotation (Line(points={{10,40},{20,40},{20,20},{0,20},{0,10}}));
      connect(gear.sun, sunInertia.flange_a) annotation (Line(points={{10,0},{30,0}}));
      connect(sunTorque.flange, sunInertia.flange_b) annotation (Line(points={{60,0},{50,0}}));
      // the native FMU's DefaultExperiment, so that an exported twin declares the same
      annotation (defaultComponentName="wormDriveTwin", experiment(StartTime=0, StopTime=1, Interval=0.01, Tolerance=1e-10),
        Documentation(info="<html><p>Interface twin of the FMU <code>WormDrive</code>.</p></html>"));
    end WormDrive;

    model TorsenT1 "Torsen T-1 differential: two gears on one case, worms coupled 1:1 reversing, axle inertias, case driven by torque or speed"
      extends WormGear.Interfaces.PartialGearParameters(ratio=4, eta_WG=0.75, eta_GW=0.5,
        T_table={253.15, 293.15, 373.15, 393.15, 413.15, 433.15, 453.15, 473.15},
        eta_WG_table={0.8, 0.9, 0.92, 0.92, 0.92, 0.92, 0.92, 0.92},
        eta_GW_table={0.6, 0.75, 0.8, 0.8, 0.8, 0.8, 0.8, 0.8}, nTable=3,
        final useHeatPort=true, final useThermalMass=true, final fixedStartTemperature=true);
      extends BaseClasses.NativeSolverParameters;
      extends WormGear.Icons.FMUTwin;
      parameter Types.CaseDrive caseDrive = Types.CaseDrive.Torque "How the differential case is driven"
        annotation (Dialog(group="Bench"));
      parameter Types.Inertia J_C = 0.05 "Case inertia, ring gear included (J_C > 0; torque drive)" annotation (Dialog(group="Bench"));
      parameter Types.Inertia J_L = 1 "Left axle and wheel inertia (J_L > 0)" annotation (Dialog(group="Bench"));
      parameter Types.Inertia J_R = 1 "Right axle and wheel inertia (J_R > 0)" annotation (Dialog(group="Bench"));
      parameter Types.AngularVelocity w_C_start = 0 "Initial case speed (torque drive)" annotation (Dialog(group="Initialization"));
      parameter Types.AngularVelocity w_d_start = 0 "Initial half speed difference (w_L - w_R)/2" annotation (Dialog(group="Initialization"));
      input Types.Torque tau_case "Torque applied to the case (torque drive)";
      input Types.AngularVelocity w_case "Prescribed case speed (speed drive)";
      input Types.AngularAcceleration a_case "Prescribed case acceleration, der(w_case) (speed drive)";
      input Types.Torque tau_left "Torque applied to the left axle from outside (road load, usually < 0)";
      input Types.Torque tau_right "Torque applied to the right axle from outside (road load, usually < 0)";
      input Types.HeatFlowRate Q_flow "Heat flow into the differential through its heat port (temperature-dependent friction only)";
      output Types.AngularVelocity w_C = caseInertia.w "Case speed (speed drive: follows w_case)";
      output Types.AngularVelocity w_d = differential.w_d "Half speed difference (w_L - w_R)/2, the sun speed relative to the case";
      output Types.AngularVelocity w_L = leftAxle.w "Left axle speed";
      output Types.AngularVelocity w_R = rightAxle.w "Right axle speed";
      output Types.AngularVelocity w_P = R_WG*differential.w_d "Left worm speed relative to the case (the right worm turns at -w_P)";
      output Types.Torque tau_axle_L = differential.tau_axle_L "Torque the differential applies to the left axle";
      output Types.Torque tau_axle_R = differential.tau_axle_R "Torque the differential applies to the right axle";
      output Types.Torque tau_case_drive
        "Torque driving the case (torque drive: tau_case; speed drive: the torque the prescribed motion needs)";
      output Real bias_ratio(final unit="1") = differential.bias_ratio
        "Torque bias ratio: slower over faster axle torque while slipping, larger over smaller without slip (negative for opposite signs)";
      output Types.Power P_loss = differential.P_loss "Dissipated power of both gears (>= 0)";
      output Types.Power p_mesh_L = differential.p_mesh_L "Mesh power flow indicator of the left gear";
      output Types.Power p_mesh_R = differential.p_mesh_R "Mesh power flow indicator of the right gear";
      output Types.Efficiency eta_WG_eff = differential.eta_WG_eff "Worm-to-sun efficiency in effect";
      output Types.Efficiency eta_GW_eff = differential.eta_GW_eff "Sun-to-worm efficiency in effect";
      output Types.Energy E_kin = 0.5*(J_C*w_C^2 + J_L*w_L^2 + J_R*w_R^2) "Kinetic energy of case and axles";
      output Types.Temperature T = differential.T "Differential temperature (constant T_start unless friction is temperature-dependent)";
      output Types.Energy E_loss(start=0, fixed=true) "Dissipated energy, integral of P_loss";
      output Types.Energy E_heat(start=0, fixed=true) "Heat received through the heat port, integral of Q_flow (thermal model only)";
      output Types.Energy W_in(start=0, fixed=true) "Work done on the differential by the case drive and both axle torques";
      output Boolean locked = differential.locked
        "True while the differential is locked (stick/slip formulation: eta_GW small or negative); false in the smooth formulation";
      output Boolean slipping = if differential.stickSlip then not differential.locked else smoothSlipping
        "True while the axles slip, in both formulations: stick/slip, while not locked; smooth, from where both meshes carry more than 5*p_th (the full efficiencies act; below it the axles creep at most) until one carries less than 4*p_th";

      BaseClasses.TorsenT1 differential(w_d(stateSelect=StateSelect.prefer), final ratio=ratio, final threadType=threadType,
        final frictionModel=frictionModel, final frictionParameterization=frictionParameterization,
        final alpha=alpha, final lambda=lambda, final k=k, final eta_WG=eta_WG, final eta_GW=eta_GW,
        final T_table=T_table, final eta_WG_table=eta_WG_table, final eta_GW_table=eta_GW_table,
        final nTable=nTable, final p_th=p_th, final mu_WC=mu_WC, final mu_SC=mu_SC,
        final C_th=if temperatureDependent then C_th else 1, final T_start=T_start) annotation (Placement(transformation(extent={{-10,-10},{10,10}})));
    protected
      // the heat port input; without temperature-dependent friction the loss leaves at once, so
      // that T stays T_start (the gear is then given C_th = 1: the FMU checks C_th only where used)
      Thermal.PrescribedHeatFlow heatFlow(Q_flow=if temperatureDependent then Q_flow else -differential.P_loss)
        annotation (Placement(transformation(extent={{-40,-50},{-20,-30}})));
      // The case in either drive, with one structure: in speed drive its speed is the input
      // w_case with derivative a_case (followSpeed), in torque drive the state w_Ct, which
      // merely integrates a_case in speed drive.
      final parameter Boolean torqueDrive = caseDrive == Types.CaseDrive.Torque;
      Types.AngularVelocity w_Ct(start=w_C_start, fixed=true) "Case speed of the torque drive";
      Types.AngularAcceleration a_Ct = der(w_Ct) "Case acceleration of the torque drive";
      // the smooth formulation's slipping flag, as the C FMU decides it: on where both mesh
      // powers exceed 5*p_th (above 4*p_th, tanh(4*p/p_th) is 1 to 1e-13: the full
      // efficiencies act), off where one falls below 4*p_th (the band against chatter)
      final parameter Types.Power slipOn = if p_th > 0 then 5*p_th else 0 "Where the flag switches on";
      final parameter Types.Power slipOff = if p_th > 0 then 4*p_th else 0 "Where it switches off";
      Types.Power smallerMeshPower = min(abs(p_mesh_L), abs(p_mesh_R)) "The less loaded gear's mesh power";
      Boolean smoothSlipping(start=false) "Smooth formulation: the axles slip";
      constant Types.Inertia unitInertia = 1 "Scales the speed-drive residual to a torque";
      Components.Inertia caseInertia(final J=J_C, phi(start=0, fixed=true))
        annotation (Placement(transformation(extent={{-10,30},{10,50}})));
      Sources.Torque caseTorque(tau=tau_case_drive) "Drive torque: tau_case, or what the prescribed speed needs"
        annotation (Placement(transformation(extent={{-50,30},{-30,50}})));
      Components.Inertia leftAxle(final J=J_L) annotation (Placement(transformation(extent={{-50,-10},{-30,10}})));
      Components.Inertia rightAxle(final J=J_R) annotation (Placement(transformation(extent={{30,-10},{50,10}})));
      Sources.Torque leftLoad(tau=tau_left) annotation (Placement(transformation(extent={{-90,-10},{-70,10}})));
      Sources.Torque rightLoad(tau=tau_right) annotation (Placement(transformation(extent={{90,-10},{70,10}})));
    initial equation
      leftAxle.phi = caseInertia.phi;
      w_d = w_d_start;
      pre(smoothSlipping) = not differential.stickSlip and abs(w_d_start) > 0;   // the start motion
    equation
      connect(heatFlow.port, differential.heatPort) annotation (Line(points={{-20,-40},{0,-40},{0,-10}}));
      assert(Integer(caseDrive) >= 1 and Integer(caseDrive) <= 2, getInstanceName() + ": parameter caseDrive = "
        + String(Integer(caseDrive)) + " is out of range: it must be 1 (Torque) or 2 (Speed).");
      assert(not torqueDrive or J_C > 0, getInstanceName() + ": parameter J_C = " + String(J_C)
        + " is out of range: the case inertia must be > 0.");
      assert(J_L > 0, getInstanceName() + ": parameter J_L = " + String(J_L)
        + " is out of range: the left axle inertia must be > 0.");
      assert(J_R > 0, getInstanceName() + ": parameter J_R = " + String(J_R)
        + " is out of range: the right axle inertia must be > 0.");
      caseInertia.w = Functions.followSpeed(if torqueDrive then w_Ct else w_case, if torqueDrive then a_Ct else a_case, time);
      0 = if torqueDrive then tau_case_drive - tau_case else unitInertia*(a_Ct - a_case);
      smoothSlipping = not differential.stickSlip and (if pre(smoothSlipping) then not smallerMeshPower < slipOff
        else smallerMeshPower > slipOn);
      der(E_loss) = P_loss;
      der(E_heat) = if temperatureDependent then Q_flow else 0;
      der(W_in) = tau_case_drive*w_C + tau_left*w_L + tau_right*w_R;
      connect(caseTorque.flange, caseInertia.flange_a) annotation (Line(points={{-30,40},{-10,40}}));
      connect(caseInertia.flange_b, differential.carrier) annotation (Line(points={{10,40},{20,40},{20,20},{0,20},{0,10}}));
      connect(leftLoad.flange, leftAxle.flange_a) annotation (Line(points={{-70,0},{-50,0}}));
      connect(leftAxle.flange_b, differential.left) annotation (Line(points={{-30,0},{-10,0}}));
      connect(differential.right, rightAxle.flange_a) annotation (Line(points={{10,0},{30,0}}));
      connect(rightLoad.flange, rightAxle.flange_b) annotation (Line(points={{70,0},{50,0}}));
      // the native FMU's DefaultExperiment, so that an exported twin declares the same
      annotation (defaultComponentName="torsenTwin", experiment(StartTime=0, StopTime=1, Interval=0.01, Tolerance=1e-10),
        Documentation(info="<html><p>Interface twin of the FMU <code>TorsenT1</code>.
In speed drive the case follows <code>w_case</code> and uses <code>a_case</code> as its
derivative; <code>tau_case_drive</code> is then <code>J_C*a_case</code> plus the reaction of
the gears.</p></html>"));
    end TorsenT1;
    package BaseClasses "The gear and the differential as the twins use them: no structural parameter"
      extends WormGear.Icons.InterfacesPackage;

      partial model NativeSolverParameters "The co-simulation integrator's parameter of the native FMUs"
        parameter Integer fixedSteps(min=0, max=10000) = 0 "Co-Simulation integrator of the native FMU: 0 = adaptive and error-controlled, N = N fixed steps per communication step (real time); an exported twin integrates with its exporting tool's solver instead"
          annotation (Dialog(tab="Native FMU"));
        annotation (Documentation(info="<html><p>The native FMUs have one parameter that belongs to
their co-simulation integrator, not to the physics: <code>fixedSteps</code>. The twins declare it so
that their interface is that of the FMUs; in a Modelica simulation, or in an FMU exported from a
twin, it has no effect.</p></html>"));
      end NativeSolverParameters;

      model SunPlanetWormGear "The gear with a temperature state and the heat port for every friction model"
        extends WormGear.Interfaces.PartialSunPlanetWormGear(final useHeatPort=true, final useThermalMass=true,
          final fixedStartTemperature=true);
        annotation (Documentation(info="<html><p>The equations of
<a href=\"modelica://WormGear.Components.SunPlanetWormGear\">Components.SunPlanetWormGear</a>
with a temperature state and the heat port in every friction model (the twin feeds the port
and keeps <code>T</code> constant without temperature-dependent friction), so that the
friction model and its parameterization stay settable parameters of an exported FMU.</p></html>"));
      end SunPlanetWormGear;

      model TorsenT1 "The differential with a temperature state and the heat port for every friction model"
        extends WormGear.Interfaces.PartialTorsenT1(final useHeatPort=true, final useThermalMass=true,
          final fixedStartTemperature=true);
        annotation (Documentation(info="<html><p>The equations of
<a href=\"modelica://WormGear.Components.TorsenT1\">Components.TorsenT1</a> with the heat
port and a temperature state in every friction model, as the gear twin's.</p></html>"));
      end TorsenT1;
      annotation (Documentation(info="<html><p>The gear and the differential as the twins use them: every choice stays a parameter (no structural parameter), so that an FMU exported from a twin keeps the friction model and its parameterization settable.</p></html>"));
    end BaseClasses;
    annotation (Documentation(info="<html><p>Modelica twins of the native FMUs: the same variable names, causalities, units, parameters and defaults, with the inputs top-level. They let a Modelica tool export its own FMU of the same interface, and they are the reference the cross-check tests compare the native FMUs with.</p></html>"));
  end FMU;

  package Interfaces "Connectors and partial classes"
    extends WormGear.Icons.InterfacesPackage;

    connector Flange_a "Rotational flange (filled), plug-compatible with Modelica.Mechanics.Rotational.Interfaces.Flange_a"
      Types.Angle phi "Absolute rotation angle of the flange";
      flow Types.Torque tau "Cut torque in the flange, acting on the component";
      annotation (Documentation(info="<html><p>Rotational flange with the absolute angle <code>phi</code> and the cut torque <code>tau</code> (flow, positive into the component). Drawn filled; the same variables as <code>Modelica.Mechanics.Rotational.Interfaces.Flange_a</code>.</p></html>"),
        Icon(graphics={Ellipse(extent={{-100,100},{100,-100}}, lineColor={0,0,0}, fillColor={95,95,95}, fillPattern=FillPattern.Solid)}));
    end Flange_a;

    connector Flange_b "Rotational flange (open), plug-compatible with Modelica.Mechanics.Rotational.Interfaces.Flange_b"
      Types.Angle phi "Absolute rotation angle of the flange";
      flow Types.Torque tau "Cut torque in the flange, acting on the component";
      annotation (Documentation(info="<html><p>Rotational flange with the absolute angle <code>phi</code> and the cut torque <code>tau</code> (flow, positive into the component). Drawn open; the same variables as <code>Modelica.Mechanics.Rotational.Interfaces.Flange_b</code>.</p></html>"),
        Icon(graphics={Ellipse(extent={{-98,100},{102,-100}}, lineColor={0,0,0}, fillColor={255,255,255}, fillPattern=FillPattern.Solid)}));
    end Flange_b;

    connector RealInput = input Real "Real input signal, plug-compatible with Modelica.Blocks.Interfaces.RealInput"
      annotation (defaultComponentName="u", Icon(graphics={Polygon(points={{-100,100},{100,0},{-100,-100},{-100,100}},
        lineColor={0,0,127}, fillColor={0,0,127}, fillPattern=FillPattern.Solid)}),
        Documentation(info="<html><p>An input signal for the sources: a
<code>Modelica.Blocks</code> output (a table, a step, a controller) connects to it in a
diagram, or a modifier binds it to an expression.</p></html>"));

    connector HeatPort_a "Thermal port (filled), plug-compatible with Modelica.Thermal.HeatTransfer.Interfaces.HeatPort_a"
      Types.Temperature T "Port temperature";
      flow Types.HeatFlowRate Q_flow "Heat flow rate, positive into the component";
      annotation (Documentation(info="<html><p>Thermal port with the temperature <code>T</code> and the heat flow rate <code>Q_flow</code> (flow, positive into the component). Drawn filled; the same variables as <code>Modelica.Thermal.HeatTransfer.Interfaces.HeatPort_a</code>.</p></html>"),
        Icon(graphics={Rectangle(extent={{-100,100},{100,-100}}, lineColor={191,0,0}, fillColor={191,0,0}, fillPattern=FillPattern.Solid)}));
    end HeatPort_a;

    connector HeatPort_b "Thermal port (open), plug-compatible with Modelica.Thermal.HeatTransfer.Interfaces.HeatPort_b"
      Types.Temperature T "Port temperature";
      flow Types.HeatFlowRate Q_flow "Heat flow rate, positive into the component";
      annotation (Documentation(info="<html><p>Thermal port with the temperature <code>T</code> and the heat flow rate <code>Q_flow</code> (flow, positive into the component). Drawn open; the same variables as <code>Modelica.Thermal.HeatTransfer.Interfaces.HeatPort_b</code>.</p></html>"),
        Icon(graphics={Rectangle(extent={{-100,100},{100,-100}}, lineColor={191,0,0}, fillColor={255,255,255}, fillPattern=FillPattern.Solid)}));
    end HeatPort_b;

    partial model PartialSunPlanetGear "Icon and the three flanges of a sun-planet gear"
      Flange_a carrier "Carrier" annotation (Placement(transformation(extent={{-110,-10},{-90,10}})));
      Flange_a worm "Worm (planet), angle relative to the carrier" annotation (Placement(transformation(extent={{-10,90},{10,110}})));
      Flange_b sun "Sun" annotation (Placement(transformation(extent={{90,-10},{110,10}})));
      annotation (Documentation(info="<html><p>The icon and the three flanges of a sun-planet gear: <code>carrier</code>, <code>worm</code> (its angle measured relative to the carrier) and <code>sun</code>.</p></html>"),
        Icon(graphics={
            Rectangle(extent={{-90,8},{-40,-8}}, fillColor={160,160,164}, fillPattern=FillPattern.Solid),
            Rectangle(extent={{40,8},{90,-8}}, fillColor={160,160,164}, fillPattern=FillPattern.Solid),
            Ellipse(extent={{-40,60},{80,-60}}, lineColor={64,64,64}, fillColor={215,215,215}, fillPattern=FillPattern.Solid),
            Ellipse(extent={{0,20},{40,-20}}, fillColor={160,160,164}, fillPattern=FillPattern.Solid),
            Rectangle(extent={{-50,90},{50,60}}, lineColor={64,64,64}, fillColor={192,192,192}, fillPattern=FillPattern.Solid),
            Line(points={{-40,90},{-30,60}}), Line(points={{-20,90},{-10,60}}), Line(points={{0,90},{10,60}}),
            Line(points={{20,90},{30,60}}),
            Line(points={{-70,0},{-70,75},{-50,75}}, thickness=0.5),
            Text(extent={{-150,150},{150,110}}, textString="%name", textColor={0,0,255})}));
    end PartialSunPlanetGear;

    partial model PartialGearParameters "The parameters of one sun-planet worm gear, with the dialog layout of the gear"
      parameter Real ratio(final unit="1") = 25
        "Gear ratio R: worm speed over sun speed relative to the carrier (R > 0)" annotation (Dialog(group="Main"));
      parameter Types.ThreadType threadType = Types.ThreadType.RightHand
        "Worm thread hand (sets the sign of R_WG)" annotation (Dialog(group="Main"));
      parameter Types.FrictionModel frictionModel = Types.FrictionModel.ConstantEfficiency
        "Meshing friction model" annotation (Dialog(tab="Meshing losses", group="Friction model"));
      parameter Types.FrictionParameterization frictionParameterization = Types.FrictionParameterization.Efficiencies
        "How constant efficiencies are given" annotation (Dialog(tab="Meshing losses",
        group="Friction model", enable=frictionModel == Types.FrictionModel.ConstantEfficiency));
      parameter Types.Angle alpha = 0.3490658503988659
        "Normal pressure angle of the thread (0 < alpha < 90 deg)" annotation (Dialog(tab="Meshing losses",
        group="Geometry", enable=frictionModel == Types.FrictionModel.ConstantEfficiency
        and frictionParameterization == Types.FrictionParameterization.FrictionCoefficientAndGeometry));
      parameter Types.Angle lambda = 0.17453292519943295
        "Worm lead angle, atan(lead/(pi*pitch diameter)) (0 < lambda < 90 deg)" annotation (Dialog(tab="Meshing losses",
        group="Geometry", enable=frictionModel == Types.FrictionModel.ConstantEfficiency
        and frictionParameterization == Types.FrictionParameterization.FrictionCoefficientAndGeometry));
      parameter Real k(final unit="1") = 0.08
        "Friction coefficient of the thread contact (k > 0)" annotation (Dialog(tab="Meshing losses",
        group="Geometry", enable=frictionModel == Types.FrictionModel.ConstantEfficiency
        and frictionParameterization == Types.FrictionParameterization.FrictionCoefficientAndGeometry));
      parameter Types.Efficiency eta_WG = 0.9
        "Worm-to-sun efficiency for constant efficiency (0 < eta_WG <= 1)" annotation (Dialog(tab="Meshing losses",
        group="Efficiencies", enable=frictionModel == Types.FrictionModel.ConstantEfficiency
        and frictionParameterization == Types.FrictionParameterization.Efficiencies));
      parameter Types.Efficiency eta_GW = 0.7
        "Sun-to-worm efficiency for constant efficiency (-1 <= eta_GW <= 1; < 0: self-locking)" annotation (Dialog(tab="Meshing losses",
        group="Efficiencies", enable=frictionModel == Types.FrictionModel.ConstantEfficiency
        and frictionParameterization == Types.FrictionParameterization.Efficiencies));
      parameter Types.Temperature T_table[:] = {253.15, 293.15, 373.15}
        "Temperature points of the efficiency tables, strictly increasing" annotation (Dialog(tab="Meshing losses",
        group="Temperature-dependent efficiency", enable=frictionModel == Types.FrictionModel.TemperatureDependentEfficiency));
      parameter Types.Efficiency eta_WG_table[:] = {0.8, 0.9, 0.92}
        "Worm-to-sun efficiency at T_table, each in (0, 1]" annotation (Dialog(tab="Meshing losses",
        group="Temperature-dependent efficiency", enable=frictionModel == Types.FrictionModel.TemperatureDependentEfficiency));
      parameter Types.Efficiency eta_GW_table[:] = {0.6, 0.75, 0.8}
        "Sun-to-worm efficiency at T_table, each in (0, 1]" annotation (Dialog(tab="Meshing losses",
        group="Temperature-dependent efficiency", enable=frictionModel == Types.FrictionModel.TemperatureDependentEfficiency));
      parameter Integer nTable = size(T_table, 1)
        "Number of points used from the temperature tables (2..size(T_table, 1))" annotation (Dialog(tab="Meshing losses",
        group="Temperature-dependent efficiency", enable=frictionModel == Types.FrictionModel.TemperatureDependentEfficiency));
      parameter Types.Power p_th = 1
        "Power threshold above which the full efficiencies act (p_th > 0)" annotation (Dialog(tab="Meshing losses",
        group="Power threshold", enable=frictionModel <> Types.FrictionModel.NoMeshingLosses));
      parameter Types.RotationalDampingConstant mu_WC = 0
        "Viscous coefficient of the worm-carrier bearing (>= 0)" annotation (Dialog(tab="Viscous losses"));
      parameter Types.RotationalDampingConstant mu_SC = 0
        "Viscous coefficient of the sun-carrier bearing (>= 0)" annotation (Dialog(tab="Viscous losses"));
      parameter Boolean useHeatPort = temperatureDependent
        "= true, if the heat port is enabled (default: with temperature-dependent efficiency)"
        annotation (Evaluate=true, HideResult=true, choices(checkBox=true), Dialog(tab="Thermal", group="Heat port"));
      parameter Boolean useThermalMass = false
        "= true: a thermal mass C_th of its own (an unconnected port is then adiabatic); false: none, as the MSL's heat ports (the connected parts hold the energy and set T; connect the port)"
        annotation (Evaluate=true, HideResult=true, choices(checkBox=true), Dialog(tab="Thermal", group="Heat port",
        enable=useHeatPort));
      parameter Types.HeatCapacity C_th = 500
        "Thermal mass of the gear (C_th > 0; useThermalMass = true)" annotation (Dialog(tab="Thermal",
        group="Thermal mass", enable=useHeatPort and useThermalMass));
      parameter Types.Temperature T_start = 293.15
        "Gear temperature: at the start with a thermal mass, throughout without a heat port (T_start > 0)"
        annotation (Dialog(tab="Thermal", group="Thermal mass", enable=not useHeatPort or useThermalMass));
      parameter Boolean fixedStartTemperature = true
        "= true: T starts at T_start; false: the connected parts set the start (e.g. a fixed temperature on the port)"
        annotation (Evaluate=true, choices(checkBox=true), Dialog(tab="Thermal", group="Thermal mass",
        enable=useHeatPort and useThermalMass));
      final parameter Real R_WG(final unit="1") = if threadType == Types.ThreadType.RightHand then ratio else -ratio
        "Signed gear ratio: +ratio for a right-hand worm, -ratio for a left-hand one";
      final parameter Boolean temperatureDependent = frictionModel == Types.FrictionModel.TemperatureDependentEfficiency
        "= true, if the efficiencies follow the gear temperature through the tables";
      annotation (Documentation(info="<html><p>The parameters of one sun-planet worm gear, shared by the components and the FMU twins, with their dialog tabs and groups: main data, meshing losses (friction model, geometry or efficiencies, temperature tables, power threshold), viscous losses and the thermal choices.</p></html>"));
    end PartialGearParameters;

    partial model PartialMeshEfficiency "Gear parameters, their checks, and the efficiencies in effect at the gear temperature T"
      extends PartialGearParameters;
    protected
      final parameter Boolean validGeometry = alpha > 0 and 2*alpha < Constants.pi and lambda > 0
        and 2*lambda < Constants.pi and k > 0 "= true, if alpha, lambda and k are in range";
      final parameter Types.Efficiency eta_WG_geometry = if validGeometry then
        Functions.wormToSunEfficiency(alpha, lambda, k) else 1
        "Worm-to-sun efficiency from thread geometry and friction";
      final parameter Types.Efficiency eta_GW_geometry = if validGeometry then
        Functions.sunToWormEfficiency(alpha, lambda, k) else 1
        "Sun-to-worm efficiency from thread geometry and friction";
      // angles are compared as 2*angle < pi: omc 1.17 folds 90 deg into its code as
      // 1.570796326794897, above pi/2 in double precision, where pi prints exactly
      final parameter Boolean fromGeometry = frictionModel == Types.FrictionModel.ConstantEfficiency
        and frictionParameterization == Types.FrictionParameterization.FrictionCoefficientAndGeometry;
      final parameter Boolean givenEfficiencies = frictionModel == Types.FrictionModel.ConstantEfficiency
        and frictionParameterization == Types.FrictionParameterization.Efficiencies;

    public
      final parameter Types.Efficiency eta_GW_start(fixed=false) "Sun-to-worm efficiency in effect at the start";
      final parameter Real slopeMin(final unit="1", fixed=false)
        "Least slope d(p*f)/dp of the mesh law over every efficiency the friction model reaches";
      // no start value of T_start: without a thermal mass of its own, T is the temperature of
      // the connected parts (whose start values would conflict with it); with one, the
      // initial equation fixes it
      Types.Temperature T "Gear temperature: T_start without a heat port; the port's temperature";
      Types.Efficiency eta_WG_eff "Worm-to-sun efficiency in effect";
      Types.Efficiency eta_GW_eff "Sun-to-worm efficiency in effect";
      Types.Power P_loss "Dissipated power (>= 0): it heats the gear";
      Types.HeatFlowRate Q_flow "Heat flowing into the gear through its heat port";
    initial equation
      eta_GW_start = eta_GW_eff;
      slopeMin = Functions.reachableSlopeMin(frictionModel,
        frictionParameterization, alpha, lambda, k, eta_WG, eta_GW, T_table, eta_WG_table, eta_GW_table, nTable);
    equation
      // parameter validation: each message names the instance, the parameter and its range
      // (an enumeration is always in range in Modelica; an FMU host may set any Integer)
      assert(Integer(threadType) >= 1 and Integer(threadType) <= 2, getInstanceName() + ": parameter threadType = "
        + String(Integer(threadType)) + " is out of range: it must be 1 (RightHand) or 2 (LeftHand).");
      assert(Integer(frictionModel) >= 1 and Integer(frictionModel) <= 3, getInstanceName() + ": parameter frictionModel = "
        + String(Integer(frictionModel)) + " is out of range: it must be 1 (NoMeshingLosses), 2 (ConstantEfficiency) "
        + "or 3 (TemperatureDependentEfficiency).");
      assert(Integer(frictionParameterization) >= 1 and Integer(frictionParameterization) <= 2, getInstanceName()
        + ": parameter frictionParameterization = " + String(Integer(frictionParameterization))
        + " is out of range: it must be 1 (FrictionCoefficientAndGeometry) or 2 (Efficiencies).");
      assert(ratio > 0, getInstanceName() + ": parameter ratio = " + String(ratio)
        + " is out of range: the gear ratio must be > 0.");
      assert(mu_WC >= 0, getInstanceName() + ": parameter mu_WC = " + String(mu_WC)
        + " is out of range: the viscous coefficient must be >= 0.");
      assert(mu_SC >= 0, getInstanceName() + ": parameter mu_SC = " + String(mu_SC)
        + " is out of range: the viscous coefficient must be >= 0.");
      assert(frictionModel == Types.FrictionModel.NoMeshingLosses or p_th > 0, getInstanceName()
        + ": parameter p_th = " + String(p_th) + " is out of range: the power threshold must be > 0.");
      assert(not fromGeometry or alpha > 0 and 2*alpha < Constants.pi, getInstanceName()
        + ": parameter alpha = " + String(alpha) + " rad is out of range: the normal pressure angle must be in (0, 90) deg.");
      assert(not fromGeometry or lambda > 0 and 2*lambda < Constants.pi, getInstanceName()
        + ": parameter lambda = " + String(lambda) + " rad is out of range: the lead angle must be in (0, 90) deg.");
      assert(not fromGeometry or k > 0, getInstanceName() + ": parameter k = " + String(k)
        + " is out of range: the friction coefficient must be > 0.");
      assert(not fromGeometry or not validGeometry or eta_WG_geometry > 0, getInstanceName()
        + ": parameters k, lambda, alpha give eta_WG = " + String(eta_WG_geometry)
        + " <= 0: the worm cannot drive the sun; k*tan(lambda) must be < cos(alpha).");
      assert(not givenEfficiencies or eta_WG > 0 and eta_WG <= 1, getInstanceName()
        + ": parameter eta_WG = " + String(eta_WG) + " is out of range: it must be in (0, 1].");
      assert(not givenEfficiencies or eta_GW >= -1 and eta_GW <= 1, getInstanceName()
        + ": parameter eta_GW = " + String(eta_GW)
        + " is out of range: it must be in [-1, 1] (negative: self-locking).");
      assert(not temperatureDependent or size(eta_WG_table, 1) == size(T_table, 1), getInstanceName()
        + ": parameter eta_WG_table has " + String(size(eta_WG_table, 1)) + " points, T_table has "
        + String(size(T_table, 1)) + ": the table lengths must be equal.");
      assert(not temperatureDependent or size(eta_GW_table, 1) == size(T_table, 1), getInstanceName()
        + ": parameter eta_GW_table has " + String(size(eta_GW_table, 1)) + " points, T_table has "
        + String(size(T_table, 1)) + ": the table lengths must be equal.");
      assert(not temperatureDependent or nTable >= 2 and nTable <= size(T_table, 1), getInstanceName()
        + ": parameter nTable = " + String(nTable) + " is out of range: the temperature tables need 2 to "
        + String(size(T_table, 1)) + " points.");
      assert(not temperatureDependent or Functions.allPositive(T_table, nTable), getInstanceName()
        + ": parameter T_table is out of range: temperatures must be > 0 K.");
      assert(not temperatureDependent or Functions.strictlyIncreasing(T_table, nTable), getInstanceName()
        + ": parameter T_table must be strictly increasing.");
      assert(not temperatureDependent or Functions.firstOutside(eta_WG_table, nTable, 0, 1) == 0, getInstanceName()
        + ": parameter eta_WG_table[" + String(Functions.firstOutside(eta_WG_table, nTable, 0, 1))
        + "] is out of range: every value must be in (0, 1].");
      assert(not temperatureDependent or Functions.firstOutside(eta_GW_table, nTable, 0, 1) == 0, getInstanceName()
        + ": parameter eta_GW_table[" + String(Functions.firstOutside(eta_GW_table, nTable, 0, 1))
        + "] is out of range: every value must be in (0, 1].");
      assert(not temperatureDependent or T_start > 0, getInstanceName() + ": parameter T_start = "
        + String(T_start) + " is out of range: the temperature must be > 0 K.");

      // efficiencies by friction model
      // (if-expressions: the choices stay parameters of an exported FMU)
      eta_WG_eff = if frictionModel == Types.FrictionModel.NoMeshingLosses then 1
        elseif frictionModel == Types.FrictionModel.ConstantEfficiency then (if fromGeometry then eta_WG_geometry else eta_WG)
        else Functions.interpolateHeld(T, T_table, eta_WG_table, nTable);
      eta_GW_eff = if frictionModel == Types.FrictionModel.NoMeshingLosses then 1
        elseif frictionModel == Types.FrictionModel.ConstantEfficiency then (if fromGeometry then eta_GW_geometry else eta_GW)
        else Functions.interpolateHeld(T, T_table, eta_GW_table, nTable);

      annotation (Documentation(info="<html><p>The parameter checks (each assert names the instance, the parameter and its range) and the efficiencies in effect at the gear temperature <code>T</code> for every friction model. It also declares the loss <code>P_loss</code> and the heat flow <code>Q_flow</code> that the thermal model balances.</p></html>"));
    end PartialMeshEfficiency;
    partial model PartialThermalModel "The efficiencies and the conditional heat port, with or without a thermal mass of the gear's own"
      extends PartialMeshEfficiency;
      Interfaces.HeatPort_a heatPort(final T=T, final Q_flow=Q_flow) if useHeatPort
        "Thermal port at the gear temperature T (useHeatPort = true)"
        annotation (Placement(transformation(extent={{-10,-110},{10,-90}})));
    initial equation
      if useHeatPort and useThermalMass and fixedStartTemperature then
        T = T_start;
      end if;
    equation
      assert(not (useHeatPort and useThermalMass) or C_th > 0, getInstanceName() + ": parameter C_th = "
        + String(C_th) + " is out of range: the thermal mass must be > 0 (useThermalMass = false: none).");
      if useHeatPort and useThermalMass then
        C_th*der(T) = P_loss + Q_flow;
      elseif useHeatPort then
        0 = P_loss + Q_flow;   // all the loss leaves through the port, at the port's temperature
      else
        T = T_start;
        Q_flow = 0;
      end if;
      annotation (Documentation(info="<html>
<p>The thermal model every gear and differential of the package shares, as the MSL's
conditional heat ports:</p>
<ul>
<li><code>useHeatPort = false</code>: no port; <code>T = T_start</code> throughout and the
loss leaves the model.</li>
<li><code>useHeatPort = true</code>, <code>useThermalMass = false</code> (default): no state of
its own. All the loss leaves through the port, <code>Q_flow = -P_loss</code>, and the
connected parts set <code>T</code>: an MSL <code>FixedTemperature</code>, a
<code>HeatCapacitor</code> with a fixed start, a <code>ThermalConductor</code> or
<code>Convection</code> to an ambient. The port must be connected: left open, nothing sets
<code>T</code> and the tool reports a singular system.</li>
<li><code>useHeatPort = true</code>, <code>useThermalMass = true</code>: a thermal mass
<code>C_th*der(T) = P_loss + Q_flow</code>, starting at <code>T_start</code> (unless
<code>fixedStartTemperature = false</code>). An unconnected port is adiabatic. Do not connect
it straight to a fixed temperature or to a capacitor with a fixed start: two parts would fix
one temperature (put a conductor between them).</li>
</ul>
</html>"));
    end PartialThermalModel;

    partial model PartialSunPlanetWormGear "Mechanics, losses and thermal model of the sun-planet worm gear"
      extends PartialSunPlanetGear;
      extends PartialThermalModel;
      parameter Boolean limitLaw = false
        "= true: the limit p_th -> 0 of the mesh law with modes (held, worm drives, sun drives); false: the smooth law"
        annotation (Dialog(tab="Meshing losses", group="Mesh law"));

      Types.AngularVelocity w_P "Worm speed relative to the carrier";
      Types.AngularVelocity w_C "Carrier speed";
      Types.AngularVelocity w_S "Sun speed";
      Types.AngularVelocity w_rel = w_S - w_C "Sun speed relative to the carrier";
      Types.Torque tau_P "Torque acting on the gear at the worm flange";
      Types.Torque tau_C "Torque acting on the gear at the carrier flange";
      Types.Torque tau_S "Torque acting on the gear at the sun flange";
      Types.Torque tau_Pm "Mesh part of the worm torque";
      Types.Torque tau_Sm "Mesh part of the sun torque";
      Types.Power p_mesh "Mesh power flow indicator p (> 0: the worm drives the sun)";
      Real f_mesh(final unit="1")
        "Efficiency factor f of the mesh law R_WG*tau_Pm = -tau_Sm*f (limit law held: the factor the hold needs)";
      Integer moveDir(start=0)
        "Limit law: 0 while held, +1 or -1 while the sun turns that way relative to the carrier; smooth law: 0";
      Integer flank
        "Limit law, moving: +1 while the worm drives (f = 1/eta_WG), -1 while the sun drives (f = eta_GW)";
      Boolean held = limitLaw and moveDir == 0 "= true, while the limit law holds the gear at rest";
      Boolean jammed
        "= true at the instant the limit law finds that the sun would have to drive a self-locking worm the connected inertias cannot back-drive (J_S*eta_GW + J_P*R^2 <= 0): the rigid gear stops at once";
      Types.Torque holdReserve = if heldMode then Functions.holdReserve(tau_Sm, R_WG*tau_Pm, eta_GW_eff,
        Functions.drivenFactor(eta_WG_eff)) else 0
        "Limit law: worm torque (sun side) the hold has in reserve while held (>= 0 while it holds); 0 otherwise";
    protected
      // The equations take the modes from pre(): a new mode acts from the next event
      // iteration on, and the when-equations stay outside the algebraic loop of the torques.
      Boolean heldMode = limitLaw and pre(moveDir) == 0 "The mode the equations use";
      Real f_law(final unit="1") "The factor of the law in effect (1 while held: the path variable takes the imbalance)";
      Types.Torque s "Path variable: the worm torque imbalance the hold takes while held, unitInertia*der(w_rel) while moving";
      Types.AngularAcceleration a_rel "der(w_rel) under the limit law; 0 under the smooth law";
      constant Types.Inertia unitInertia = 1 "Gives the path variable one unit in both modes";
      Boolean enteredSunFlank "The flank changes to the sun's at this event iteration";
      Boolean wormFlankFails "Moving on the worm flank, the mesh torque has the sun flank's sign";
      Boolean sunFlankFails "Moving on the sun flank, the mesh torque has the worm flank's sign";
    initial equation
      // the mode at the start follows the start motion; a start at rest decides at initial()
      pre(moveDir) = if limitLaw and w_rel > 0 then 1 elseif limitLaw and w_rel < 0 then -1 else 0;
      pre(flank) = 1;
      pre(enteredSunFlank) = false;
    equation
      // kinematics, exact at position level (phi_P is measured relative to the carrier)
      R_WG*(sun.phi - carrier.phi) = worm.phi;
      w_P = der(worm.phi);
      w_C = der(carrier.phi);
      w_S = der(sun.phi);

      // torques: mesh part plus viscous part; the carrier reacts the sun torque
      tau_P = worm.tau;
      tau_C = carrier.tau;
      tau_S = sun.tau;
      tau_C = -tau_S;
      tau_P = tau_Pm + mu_WC*w_P;
      tau_S = tau_Sm + mu_SC*w_rel;
      p_mesh = -tau_Sm*w_rel;

      // (limitLaw is a parameter: the if-equation keeps both laws in an exported FMU; the
      // friction model is an if-expression so that it stays a parameter of an FMU)
      if limitLaw then
        // held: w_rel stays, the mesh takes any imbalance within its band; moving: the factor
        // of the flank in effect (tau_Sm*f is continuous where the flank changes, at tau_Sm = 0)
        f_law = if heldMode then 1 elseif pre(flank) > 0 then Functions.drivenFactor(eta_WG_eff) else eta_GW_eff;
        R_WG*tau_Pm + tau_Sm*f_law = if heldMode then s else 0;
        a_rel = der(w_rel);
        a_rel = if heldMode then 0 else s/unitInertia;
      else
        // smooth, event-free mesh law
        f_law = if frictionModel == Types.FrictionModel.NoMeshingLosses then 1
          else Functions.meshFactor(p_mesh, eta_WG_eff, eta_GW_eff, p_th);
        R_WG*tau_Pm = -tau_Sm*f_law;
        s = 0;
        a_rel = 0;
      end if;
      f_mesh = if heldMode then (if noEvent(abs(tau_Sm) > 0) then -R_WG*tau_Pm/tau_Sm else 1) else f_law;
      P_loss = p_mesh*(f_mesh - 1) + mu_SC*w_rel^2 + mu_WC*w_P^2;

      // limit law, the flank: each must carry a mesh torque of its own sign (worm drives:
      // tau_Sm*moveDir <= 0). Every start tries the worm flank first; a sun flank that fails
      // at the instant it was entered leaves no consistent motion: a jam.
      wormFlankFails = limitLaw and not heldMode and pre(flank) > 0 and tau_Sm*pre(moveDir) > 0;
      sunFlankFails = limitLaw and not heldMode and pre(flank) < 0 and tau_Sm*pre(moveDir) < 0;
      flank = if heldMode or not limitLaw then 1 elseif wormFlankFails then -1 elseif sunFlankFails then 1
        else pre(flank);
      enteredSunFlank = pre(flank) > 0 and flank < 0;
      jammed = sunFlankFails and pre(enteredSunFlank);
      // limit law, the motion: a hold releases when its reserve is used up (decided at
      // initial() too: a load applied from the start), the way the worm torque leaves the
      // band; a motion stops where the speed passes zero while slowing down, or at a jam
      when {initial(), heldMode and holdReserve < 0,
            not heldMode and w_rel*pre(moveDir) < 0 and a_rel*pre(moveDir) < 0, jammed} then
        moveDir = if not limitLaw then 0
          elseif heldMode then (if holdReserve < 0 then Functions.releaseDirection(tau_Sm, R_WG*tau_Pm,
            eta_GW_eff, Functions.drivenFactor(eta_WG_eff)) else 0)
          elseif jammed or w_rel*pre(moveDir) < 0 and a_rel*pre(moveDir) < 0 then 0
          else pre(moveDir);
      end when;
      annotation (Documentation(info="<html><p>The kinematics, the mesh and viscous torques, the loss and the thermal model of one sun-planet worm gear, under the smooth mesh law or its limit law (<code>limitLaw</code>). <a href=\"modelica://WormGear.Components.SunPlanetWormGear\">Components.SunPlanetWormGear</a> documents the equations.</p></html>"));
    end PartialSunPlanetWormGear;

    partial model PartialTorsenT1 "Kinematics, mesh torques, stick/slip, losses and thermal model of the Torsen T-1"
      extends PartialThermalModel(ratio=4, eta_WG=0.75, eta_GW=0.5);
      Interfaces.Flange_a carrier "Differential case: the carrier of both gears (driven by the ring gear)"
        annotation (Placement(transformation(extent={{-10,90},{10,110}})));
      Interfaces.Flange_b left "Left axle: the sun of the left gear"
        annotation (Placement(transformation(extent={{-110,-10},{-90,10}})));
      Interfaces.Flange_b right "Right axle: the sun of the right gear"
        annotation (Placement(transformation(extent={{90,-10},{110,10}})));

      final parameter Boolean stickSlip = slopeMin <= 0
        "= true, if the mesh torques of the smooth law are not unique for these efficiencies: the stick/slip limit of the law is used";
      final parameter Boolean selfLocking = eta_GW_start <= 0
        "= true, if no sun can drive its worm: the differential never slips (then also stickSlip)";

      Types.AngularVelocity w_C "Case speed";
      Types.AngularVelocity w_L "Left axle speed";
      Types.AngularVelocity w_R "Right axle speed";
      Types.AngularVelocity w_d "Half speed difference (w_L - w_R)/2: the left sun turns at +w_d, the right at -w_d relative to the case";
      Types.AngularAcceleration a_d "Slip acceleration der(w_d)";
      Types.Torque tau_SL "Torque acting on the left sun from the left axle";
      Types.Torque tau_SR "Torque acting on the right sun from the right axle";
      Types.Torque tau_axle_L = -tau_SL "Torque the differential applies to the left axle";
      Types.Torque tau_axle_R = -tau_SR "Torque the differential applies to the right axle";
      Types.Torque tau_SLm "Mesh part of the left sun torque";
      Types.Torque tau_SRm "Mesh part of the right sun torque";
      Types.Power p_mesh_L "Mesh power flow indicator of the left gear";
      Types.Power p_mesh_R "Mesh power flow indicator of the right gear";
      Real f_L(final unit="1") "Mesh factor of the left gear";
      Real f_R(final unit="1") "Mesh factor of the right gear";
      Real bias_ratio(final unit="1") = Functions.biasRatio(if locked then 0 else w_d, tau_axle_L, tau_axle_R)
        "Torque bias ratio: slower over faster axle torque while slipping, larger over smaller without slip";
      Integer slipDirection(start=0)
        "Stick/slip limit: 0 while locked, +1 or -1 while slipping (w_d > 0 or < 0)";
      Boolean locked = stickSlip and slipDirection == 0 "= true, while the differential is locked";
      Types.Torque lockReserve = if lockedMode then Functions.lockReserve(tau_SL, tau_SR, eta_GW_eff, Functions.drivenFactor(eta_WG_eff)) else 0
        "Friction torque the lock holds in reserve while locked (>= 0 while it holds; 0 when not locked)";
    protected
      // The equations take the mode from pre(slipDirection): the new mode acts from the next
      // event iteration on (the same motion, as the iteration ends with pre = new), and the
      // when-equations that switch it stay outside the algebraic loop of the mesh torques.
      Boolean lockedMode = stickSlip and pre(slipDirection) == 0 "The mode the equations use";
      Types.Torque s "Path variable: the worm torque imbalance the lock takes while locked, unitInertia*a_d while slipping";
      constant Types.Inertia unitInertia = 1 "Gives the path variable one unit in both modes";
    initial equation
      // the mode at the start follows the start motion: slipping where the axles turn apart
      pre(slipDirection) = if stickSlip and w_d > 0 then 1 elseif stickSlip and w_d < 0 then -1 else 0;
      // a self-locking differential never slips, so it must start locked (it then stays locked)
      assert(not selfLocking or noEvent(abs(w_d) <= 1e-10*(1 + abs(w_C))), getInstanceName() + ": parameter eta_GW = "
        + String(eta_GW_start) + " makes the differential self-locking (eta_GW <= 0): no sun can "
        + "drive its worm, so it cannot slip and must start locked (equal axle speeds).");
    equation

      // kinematics: the suns turn at +w_d and -w_d relative to the case (worms coupled 1:1 reversing)
      left.phi + right.phi = 2*carrier.phi;
      w_C = der(carrier.phi);
      w_L = der(left.phi);
      w_R = der(right.phi);
      w_d = 0.5*(w_L - w_R);
      a_d = der(w_d);

      // torques: massless gears, the case reacts both suns
      tau_SL = left.tau;
      tau_SR = right.tau;
      carrier.tau + tau_SL + tau_SR = 0;
      tau_SLm = tau_SL - mu_SC*w_d;
      tau_SRm = tau_SR + mu_SC*w_d;
      p_mesh_L = -tau_SLm*w_d;
      p_mesh_R = tau_SRm*w_d;

      // mesh factors: the smooth law, or its limit p_th -> 0 (by the direction of each mesh power)
      // (stickSlip is computed at initialization, so no tool picks this branch at translation;
      // the friction model is an if-expression so that it stays a parameter of an FMU)
      if stickSlip then
        // by the sign of each mesh power (tau_Sm*f is continuous where the factor switches)
        f_L = if lockedMode then 1 elseif tau_SLm*pre(slipDirection) < 0 then Functions.drivenFactor(eta_WG_eff) else eta_GW_eff;
        f_R = if lockedMode then 1 elseif tau_SRm*pre(slipDirection) > 0 then Functions.drivenFactor(eta_WG_eff) else eta_GW_eff;
      else
        f_L = if frictionModel == Types.FrictionModel.NoMeshingLosses then 1
          else Functions.meshFactor(p_mesh_L, eta_WG_eff, eta_GW_eff, p_th);
        f_R = if frictionModel == Types.FrictionModel.NoMeshingLosses then 1
          else Functions.meshFactor(p_mesh_R, eta_WG_eff, eta_GW_eff, p_th);
      end if;

      // massless worms, coupled without loss: equal worm torques; or the lock takes the imbalance
      tau_SLm*f_L - tau_SRm*f_R - 2*mu_WC*R_WG^2*w_d = if lockedMode then s else 0;
      a_d = if lockedMode then 0 else s/unitInertia;
      P_loss = p_mesh_L*(f_L - 1) + p_mesh_R*(f_R - 1) + 2*(mu_SC + mu_WC*R_WG^2)*w_d^2;

      // stick/slip: unlock when the reserve is used up, lock when the slip reaches zero while
      // slowing down (a_d against the slip: an unlock leaves the integrator's residue of w_d,
      // of either sign, in a slip that speeds up; without this test a residue against the
      // new direction relocks at once, and the lock and unlock alternate in one event)
      // (initial(): a lock whose reserve is already used up at the start, loads applied from
      // t = 0, has no crossing to fire on; it is left at once, as the FMUs do)
      when {initial(), lockReserve < 0} then
        slipDirection = if lockedMode and lockReserve < 0 then Functions.unlockDirection(tau_SL, tau_SR,
          eta_GW_eff, Functions.drivenFactor(eta_WG_eff)) else pre(slipDirection);
      elsewhen pre(slipDirection) <> 0 and w_d*pre(slipDirection) < 0 and a_d*pre(slipDirection) < 0 then
        slipDirection = 0;
      end when;
      annotation (Icon(graphics={
            Rectangle(extent={{-70,70},{70,-70}}, lineColor={64,64,64}, fillColor={215,215,215}, fillPattern=FillPattern.Solid),
            Rectangle(extent={{-100,8},{-70,-8}}, fillColor={160,160,164}, fillPattern=FillPattern.Solid),
            Rectangle(extent={{70,8},{100,-8}}, fillColor={160,160,164}, fillPattern=FillPattern.Solid),
            Rectangle(extent={{-8,100},{8,70}}, fillColor={160,160,164}, fillPattern=FillPattern.Solid),
            Ellipse(extent={{-60,30},{-20,-30}}, fillColor={255,255,255}, fillPattern=FillPattern.Solid),
            Ellipse(extent={{20,30},{60,-30}}, fillColor={255,255,255}, fillPattern=FillPattern.Solid),
            Line(points={{-40,40},{40,40}}, thickness=1),
            Text(extent={{-150,150},{150,110}}, textString="%name", textColor={0,0,255})}),
        Documentation(info="<html><p>The kinematics, mesh torques, stick/slip modes, loss and thermal model of the Torsen T-1 differential. <a href=\"modelica://WormGear.Components.TorsenT1\">Components.TorsenT1</a> documents the two formulations.</p></html>"));
    end PartialTorsenT1;
    annotation (Documentation(info="<html><p>Connectors plug-compatible with the Modelica Standard Library's, and the partial classes that hold each equation of the gear and the differential once.</p></html>"));
  end Interfaces;

  package Functions "Efficiencies, the smooth mesh law, table interpolation and checks"
    extends WormGear.Icons.FunctionsPackage;

    function wormToSunEfficiency "Worm-to-sun efficiency eta_WG of a thread with friction"
      extends WormGear.Icons.Function;
      input Types.Angle alpha "Normal pressure angle";
      input Types.Angle lambda "Lead angle";
      input Real k(final unit="1") "Friction coefficient";
      output Types.Efficiency eta_WG "Worm-to-sun efficiency";
    algorithm
      eta_WG := (cos(alpha) - k*tan(lambda))/(cos(alpha) + k/tan(lambda));
      annotation (Documentation(info="<html><pre>  eta_WG = (cos(alpha) - k*tan(lambda))/(cos(alpha) + k/tan(lambda))</pre></html>"));
    end wormToSunEfficiency;

    function sunToWormEfficiency "Sun-to-worm efficiency eta_GW of a thread with friction (<= 0: self-locking)"
      extends WormGear.Icons.Function;
      input Types.Angle alpha "Normal pressure angle";
      input Types.Angle lambda "Lead angle";
      input Real k(final unit="1") "Friction coefficient";
      output Types.Efficiency eta_GW "Sun-to-worm efficiency";
    algorithm
      eta_GW := (cos(alpha) - k/tan(lambda))/(cos(alpha) + k*tan(lambda));
      annotation (Documentation(info="<html><pre>  eta_GW = (cos(alpha) - k/tan(lambda))/(cos(alpha) + k*tan(lambda))</pre></html>"));
    end sunToWormEfficiency;

    function geometryEfficiencies "Both efficiencies of a thread with friction"
      extends WormGear.Icons.Function;
      input Types.Angle alpha "Normal pressure angle";
      input Types.Angle lambda "Lead angle";
      input Real k(final unit="1") "Friction coefficient";
      output Types.Efficiency eta_WG "Worm-to-sun efficiency";
      output Types.Efficiency eta_GW "Sun-to-worm efficiency";
    algorithm
      eta_WG := wormToSunEfficiency(alpha, lambda, k);
      eta_GW := sunToWormEfficiency(alpha, lambda, k);
      annotation (Documentation(info="<html><p>Both efficiencies of a thread with friction coefficient <code>k</code>, normal pressure angle <code>alpha</code> and lead angle <code>lambda</code>: <code>eta_WG</code> from <a href=\"modelica://WormGear.Functions.wormToSunEfficiency\">wormToSunEfficiency</a> and <code>eta_GW</code> from <a href=\"modelica://WormGear.Functions.sunToWormEfficiency\">sunToWormEfficiency</a>.</p></html>"));
    end geometryEfficiencies;

    function meshFactor "Smooth efficiency factor f(p) of the mesh law R_WG*tau_Pm = -tau_Sm*f"
      extends WormGear.Icons.Function;
      input Types.Power p "Mesh power flow indicator";
      input Types.Efficiency eta_WG "Worm-to-sun efficiency";
      input Types.Efficiency eta_GW "Sun-to-worm efficiency";
      input Types.Power p_th "Power threshold (> 0)";
      output Real f(final unit="1") "Mesh factor";
    protected
      Real A "1/eta_WG - 1";
      Real B "1 - eta_GW";
      Real h "tanh(4*p/p_th)";
    algorithm
      // outside the domain (eta_WG <= 0 or p_th <= 0, which the gear's asserts reject) the
      // factor stays finite, so that a tool evaluating equations first still reaches them
      A := if eta_WG > 0 then 1/eta_WG - 1 else 0;
      B := 1 - eta_GW;
      h := if p_th > 0 then tanh(4*p/p_th) else 0;
      f := 1 + ((A + B)*h + (A - B)*h^2)/2;
      annotation (smoothOrder=100, Documentation(info="<html>
<pre>  f = 1 + ((A + B)*h + (A - B)*h^2)/2,   h = tanh(4*p/p_th)
  A = 1/eta_WG - 1,   B = 1 - eta_GW</pre>
<p><code>f(0) = 1</code>, <code>f</code> tends to <code>1/eta_WG</code> for
<code>p &gt;&gt; p_th</code> and to <code>eta_GW</code> for <code>p &lt;&lt; -p_th</code>;
<code>p*(f - 1) &gt;= 0</code> for every <code>p</code>.</p></html>"));
    end meshFactor;

    function drivenFactor "Mesh factor of a worm-driven mesh in the limit p_th -> 0: 1/eta_WG"
      extends WormGear.Icons.Function;
      input Types.Efficiency eta_WG "Worm-to-sun efficiency (> 0)";
      output Real f(final unit="1") "1/eta_WG";
    algorithm
      // finite outside the domain (eta_WG <= 0, which the asserts reject), as meshFactor
      f := if eta_WG > 0 then 1/eta_WG else 1;
      annotation (Documentation(info="<html><p>The mesh factor of a worm-driven mesh in the limit <code>p_th -&gt; 0</code>: <code>1/eta_WG</code>.</p></html>"));
    end drivenFactor;

    function efficiencies "Worm-to-sun (or sun-to-worm) efficiency in effect at temperature T, by friction model"
      extends WormGear.Icons.Function;
      input Types.FrictionModel frictionModel "Meshing friction model";
      input Types.FrictionParameterization frictionParameterization "How constant efficiencies are given";
      input Types.Angle alpha "Normal pressure angle";
      input Types.Angle lambda "Lead angle";
      input Real k(final unit="1") "Friction coefficient";
      input Types.Efficiency eta_WG "Constant worm-to-sun efficiency";
      input Types.Efficiency eta_GW "Constant sun-to-worm efficiency";
      input Types.Temperature T_table[:] "Temperature points";
      input Types.Efficiency eta_WG_table[:] "Worm-to-sun efficiency at T_table";
      input Types.Efficiency eta_GW_table[:] "Sun-to-worm efficiency at T_table";
      input Integer nTable "Number of table points used";
      input Types.Temperature T "Temperature";
      input Boolean gearToWorm = false "= true, to return eta_GW instead of eta_WG";
      output Types.Efficiency eta "Efficiency in effect";
    algorithm
      if frictionModel == Types.FrictionModel.NoMeshingLosses then
        eta := 1;
      elseif frictionModel == Types.FrictionModel.ConstantEfficiency then
        if frictionParameterization == Types.FrictionParameterization.FrictionCoefficientAndGeometry then
          eta := if gearToWorm then sunToWormEfficiency(alpha, lambda, k) else wormToSunEfficiency(alpha, lambda, k);
        else
          eta := if gearToWorm then eta_GW else eta_WG;
        end if;
      else
        eta := if gearToWorm then interpolateHeld(T, T_table, eta_GW_table, nTable)
          else interpolateHeld(T, T_table, eta_WG_table, nTable);
      end if;
      annotation (Documentation(info="<html><p>The worm-to-sun efficiency (the sun-to-worm one with <code>gearToWorm = true</code>) a friction model gives at the temperature <code>T</code>: 1 without meshing losses, the constant value (from geometry or given), or the table interpolated at <code>T</code>.</p></html>"));
    end efficiencies;

    function meshSlope "Slope d(p*f)/dp of the smooth mesh law at u = 4*p/p_th"
      extends WormGear.Icons.Function;
      input Types.Efficiency eta_WG "Worm-to-sun efficiency (> 0)";
      input Types.Efficiency eta_GW "Sun-to-worm efficiency";
      input Real u(final unit="1") "Scaled mesh power 4*p/p_th";
      output Real g(final unit="1") "d(p*f)/dp";
    protected
      Real A = 1/eta_WG - 1;
      Real B = 1 - eta_GW;
      Real h = tanh(u);
    algorithm
      g := 1 + ((A + B)*h + (A - B)*h^2)/2 + u*((A + B)/2 + (A - B)*h)*(1 - h^2);
      annotation (Documentation(info="<html><p>The slope <code>d(p*f)/dp</code> of the smooth mesh law at the scaled power <code>u = 4*p/p_th</code>. Where it is negative the law is not monotonic and connected inertias may leave the mesh torque not unique.</p></html>"));
    end meshSlope;

    function meshSlopeMin "Least slope d(p*f)/dp of the smooth mesh law over all mesh powers"
      extends WormGear.Icons.Function;
      input Types.Efficiency eta_WG "Worm-to-sun efficiency (> 0)";
      input Types.Efficiency eta_GW "Sun-to-worm efficiency";
      output Real g_min(final unit="1") "min over p of d(p*f)/dp (independent of p_th)";
    protected
      constant Real du = 0.05 "Sampling step of u = 4*p/p_th";
      constant Real phi = 0.6180339887498949 "Golden-section ratio";
      Real A "eta_WG, guarded";
      Real g;
      Real u_best = 0;
      Real g_best;
      Real lo;
      Real hi;
      Real x1;
      Real x2;
      Real g1;
      Real g2;
    algorithm
      // eta_WG <= 0 is rejected by its own check; 1 keeps this function finite meanwhile
      A := if eta_WG > 0 then eta_WG else 1;
      // the tails tend to eta_GW and 1/eta_WG; beyond |u| = 16 they equal them to 1e-13
      g_best := meshSlope(A, eta_GW, 0);
      for i in -320:320 loop
        g := meshSlope(A, eta_GW, i*du);
        u_best := if g < g_best then i*du else u_best;
        g_best := min(g, g_best);
      end for;
      // golden-section refinement around the best sample
      lo := u_best - du;
      hi := u_best + du;
      for i in 1:80 loop
        x1 := hi - phi*(hi - lo);
        x2 := lo + phi*(hi - lo);
        g1 := meshSlope(A, eta_GW, x1);
        g2 := meshSlope(A, eta_GW, x2);
        hi := if g1 < g2 then x2 else hi;
        lo := if g1 < g2 then lo else x1;
      end for;
      g_min := if eta_WG > 0 then min({eta_GW, 1/A, g_best, g1, g2}) else 1;
      annotation (Documentation(info="<html><p>Where <code>g_min &gt; 0</code> the torque a mesh
passes on rises with the torque it carries, for every mesh power; benches with inertias on
both sides of the mesh then have unique mesh torques (see the User's Guide,
<a href=\"modelica://WormGear.UsersGuide.WellPosedness\">Well-posedness</a>).</p></html>"));
    end meshSlopeMin;

    function reachableSlopeMin "Least mesh-law slope over every efficiency pair a friction model can reach"
      extends WormGear.Icons.Function;
      input Types.FrictionModel frictionModel "Meshing friction model";
      input Types.FrictionParameterization frictionParameterization "How constant efficiencies are given";
      input Types.Angle alpha "Normal pressure angle";
      input Types.Angle lambda "Lead angle";
      input Real k(final unit="1") "Friction coefficient";
      input Types.Efficiency eta_WG "Constant worm-to-sun efficiency";
      input Types.Efficiency eta_GW "Constant sun-to-worm efficiency";
      input Types.Temperature T_table[:] "Temperature points";
      input Types.Efficiency eta_WG_table[:] "Worm-to-sun efficiency at T_table";
      input Types.Efficiency eta_GW_table[:] "Sun-to-worm efficiency at T_table";
      input Integer nTable "Number of table points used";
      output Real g_min(final unit="1") "Least slope";
    protected
      Real geometry = if alpha > 0 and lambda > 0 and k > 0 then
        meshSlopeMin(wormToSunEfficiency(alpha, lambda, k), sunToWormEfficiency(alpha, lambda, k)) else 1;
    algorithm
      g_min := if frictionModel == Types.FrictionModel.NoMeshingLosses then 1
        elseif frictionModel == Types.FrictionModel.TemperatureDependentEfficiency then
          tableSlopeMin(eta_WG_table, eta_GW_table, nTable)
        elseif frictionParameterization == Types.FrictionParameterization.FrictionCoefficientAndGeometry then
          geometry
        else meshSlopeMin(eta_WG, eta_GW);
      annotation (Documentation(info="<html><p>The least slope of the smooth mesh law over every efficiency pair the friction model can reach: the constant pair, or every pair of the temperature tables. The uniqueness conditions of the package compare it with zero.</p></html>"));
    end reachableSlopeMin;

    function tableSlopeMin "Least mesh-law slope over efficiency tables, linear between their points"
      extends WormGear.Icons.Function;
      input Types.Efficiency eta_WG_table[:] "Worm-to-sun efficiencies";
      input Types.Efficiency eta_GW_table[:] "Sun-to-worm efficiencies";
      input Integer nTable "Number of table points used";
      output Real g_min(final unit="1") "Least slope";
    protected
      Real w;
    algorithm
      g_min := 1;
      for i in 1:min({nTable, size(eta_WG_table, 1), size(eta_GW_table, 1)}) - 1 loop
        for j in 0:16 loop
          w := j/16;
          g_min := min(g_min, meshSlopeMin((1 - w)*eta_WG_table[i] + w*eta_WG_table[i + 1],
            (1 - w)*eta_GW_table[i] + w*eta_GW_table[i + 1]));
        end for;
      end for;
      annotation (Documentation(info="<html><p>The least slope of the smooth mesh law over efficiency tables that are linear between their points, held beyond their ends.</p></html>"));
    end tableSlopeMin;

    function lockReserve "Friction torque a locked Torsen holds in reserve (>= 0: the lock holds)"
      extends WormGear.Icons.Function;
      input Types.Torque tau_SL "Left sun torque";
      input Types.Torque tau_SR "Right sun torque";
      input Real f_lo(final unit="1") "Least mesh factor, eta_GW";
      input Real f_hi(final unit="1") "Largest mesh factor, 1/eta_WG";
      output Types.Torque reserve "Overlap of the worm-side torque intervals tau_S*[f_lo, f_hi] of both gears";
    algorithm
      reserve := min(max(tau_SL*f_lo, tau_SL*f_hi), max(tau_SR*f_lo, tau_SR*f_hi))
        - max(min(tau_SL*f_lo, tau_SL*f_hi), min(tau_SR*f_lo, tau_SR*f_hi));
      annotation (Documentation(info="<html><p>The friction torque a locked Torsen still holds in reserve for its sun torques: the distance of the worm-torque balance to the nearer end of the band the efficiencies allow. The lock holds while it is &gt;= 0.</p></html>"));
    end lockReserve;

    function unlockDirection "Direction in which a Torsen whose lock no longer holds starts to slip"
      extends WormGear.Icons.Function;
      input Types.Torque tau_SL "Left sun torque";
      input Types.Torque tau_SR "Right sun torque";
      input Real f_lo(final unit="1") "Least mesh factor, eta_GW";
      input Real f_hi(final unit="1") "Largest mesh factor, 1/eta_WG";
      output Integer direction "+1: w_d grows, -1: w_d falls";
    algorithm
      // even the most resisting factors leave the worms a net torque: they turn with it
      direction := if min(tau_SL*f_lo, tau_SL*f_hi) > max(tau_SR*f_lo, tau_SR*f_hi) then 1 else -1;
      annotation (Documentation(info="<html><p>The direction (+1 or -1) in which a Torsen whose lock reserve is used up starts to slip: the side of the band the worm-torque balance left.</p></html>"));
    end unlockDirection;

    function holdReserve "Worm torque a held sun-planet worm gear has in reserve (>= 0: the hold holds)"
      extends WormGear.Icons.Function;
      input Types.Torque tau_Sm "Mesh part of the sun torque";
      input Types.Torque y "Mesh part of the worm torque on the sun side, R_WG*tau_Pm";
      input Real f_lo(final unit="1") "Least mesh factor, eta_GW";
      input Real f_hi(final unit="1") "Largest mesh factor, 1/eta_WG";
      output Types.Torque reserve "Distance of y inside the band -tau_Sm*[f_lo, f_hi] the mesh holds";
    algorithm
      reserve := min(y - min(-tau_Sm*f_lo, -tau_Sm*f_hi), max(-tau_Sm*f_lo, -tau_Sm*f_hi) - y);
      annotation (Documentation(info="<html><p>The worm torque a held sun-planet worm gear (limit law, at rest) still has in reserve: the distance of <code>R_WG*tau_worm</code> to the nearer end of the band <code>-tau_sun*[eta_GW, 1/eta_WG]</code>. The hold holds while it is &gt;= 0.</p></html>"));
    end holdReserve;

    function releaseDirection "Direction in which a held sun-planet worm gear whose hold no longer holds starts to turn"
      extends WormGear.Icons.Function;
      input Types.Torque tau_Sm "Mesh part of the sun torque";
      input Types.Torque y "Mesh part of the worm torque on the sun side, R_WG*tau_Pm";
      input Real f_lo(final unit="1") "Least mesh factor, eta_GW";
      input Real f_hi(final unit="1") "Largest mesh factor, 1/eta_WG";
      output Integer direction "+1: the sun turns positive relative to the carrier, -1: negative";
    algorithm
      // the way the worm torque leaves the band
      direction := if y - min(-tau_Sm*f_lo, -tau_Sm*f_hi) > max(-tau_Sm*f_lo, -tau_Sm*f_hi) - y then 1 else -1;
      annotation (Documentation(info="<html><p>The direction (+1 or -1) in which a held sun-planet worm gear whose reserve is used up starts to turn: the side of the friction band the worm torque left.</p></html>"));
    end releaseDirection;

    function lockingPower "Mesh power p* < 0 at which the mesh factor of a self-locking gear vanishes"
      extends WormGear.Icons.Function;
      input Types.Efficiency eta_WG "Worm-to-sun efficiency";
      input Types.Efficiency eta_GW "Sun-to-worm efficiency (< 0)";
      input Types.Power p_th "Power threshold";
      output Types.Power p_star "Root of f in (-inf, 0); 0 if the gear is not self-locking";
    protected
      Real a;
      Real b;
      Real h;
    algorithm
      // f = 1 + b*h + a*h^2 with a = (A - B)/2, b = (A + B)/2; the root in (-1, 0)
      a := (1/eta_WG - 1 - (1 - eta_GW))/2;
      b := (1/eta_WG - 1 + (1 - eta_GW))/2;
      h := if eta_GW < 0 then -2/(b + sqrt(b^2 - 4*a)) else 0;
      p_star := p_th/4*0.5*log((1 + h)/(1 - h));
      annotation (Documentation(info="<html><p>The creep speed of a self-locking gear under a sun
torque <code>tau_0</code> is <code>|p*|/|tau_0|</code>.</p></html>"));
    end lockingPower;

    function interpolateHeld "Linear interpolation in a table, held constant beyond its ends"
      extends WormGear.Icons.Function;
      input Real x "Abscissa";
      input Real xs[:] "Strictly increasing abscissae";
      input Real ys[:] "Ordinates, as many as abscissae";
      input Integer n = size(xs, 1) "Number of leading points used (>= 1)";
      output Real y "Interpolated value";
    algorithm
      y := ys[1];
      for i in 1:min({n, size(xs, 1), size(ys, 1)}) - 1 loop
        y := if x > xs[i] then ys[i] + (ys[i + 1] - ys[i])*(min(x, xs[i + 1]) - xs[i])/(xs[i + 1] - xs[i]) else y;
      end for;
      annotation (Documentation(info="<html><p>Uses the first <code>n</code> points; below
<code>xs[1]</code> returns <code>ys[1]</code>, above <code>xs[n]</code> returns
<code>ys[n]</code>.</p></html>"));
    end interpolateHeld;

    function strictlyIncreasing "True if the first n values strictly increase and 2 <= n <= size(x, 1)"
      extends WormGear.Icons.Function;
      input Real x[:] "Values";
      input Integer n = size(x, 1) "Number of leading values checked";
      output Boolean result "= true, if x[1] < x[2] < ... < x[n]";
    algorithm
      result := n >= 2 and n <= size(x, 1);
      for i in 1:min(n, size(x, 1)) - 1 loop
        result := result and x[i + 1] > x[i];
      end for;
      annotation (Documentation(info="<html><p>True if the first <code>n</code> values strictly increase and <code>n</code> is a valid count; the check of <code>T_table</code>.</p></html>"));
    end strictlyIncreasing;

    function firstOutside "Index of the first of the first n values outside (lower, upper], 0 if none"
      extends WormGear.Icons.Function;
      input Real x[:] "Values";
      input Integer n = size(x, 1) "Number of leading values checked";
      input Real lower "Exclusive lower bound";
      input Real upper "Inclusive upper bound";
      output Integer index "Least i with not (lower < x[i] <= upper), or 0";
    algorithm
      index := 0;
      for i in min(n, size(x, 1)):-1:1 loop
        if not (x[i] > lower and x[i] <= upper) then
          index := i;
        end if;
      end for;
      annotation (Documentation(info="<html><p>The index of the first of the first <code>n</code> values outside <code>(lower, upper]</code>, or 0 if there is none, so that an assert can name the bad table entry.</p></html>"));
    end firstOutside;

    function allPositive "True if each of the first n values is > 0"
      extends WormGear.Icons.Function;
      input Real x[:] "Values";
      input Integer n = size(x, 1) "Number of leading values checked";
      output Boolean result "= true, if x[i] > 0 for i in 1:n";
    algorithm
      result := true;
      for i in 1:min(n, size(x, 1)) loop
        result := result and x[i] > 0;
      end for;
      annotation (Documentation(info="<html><p>True if each of the first <code>n</code> values is &gt; 0; the check that table temperatures are absolute.</p></html>"));
    end allPositive;


    function biasRatio "Torque bias ratio: slower over faster axle torque while slipping, larger over smaller without slip"
      extends WormGear.Icons.Function;
      input Types.AngularVelocity w_d "Half speed difference (w_L - w_R)/2";
      input Types.Torque tau_L "Torque on the left axle";
      input Types.Torque tau_R "Torque on the right axle";
      output Real ratio(final unit="1") "Bias ratio (negative for torques of opposite signs; 0 if the divisor is 0)";
    protected
      Types.Torque num;
      Types.Torque den;
    algorithm
      num := if w_d > 0 then tau_R elseif w_d < 0 then tau_L
        elseif abs(tau_L) >= abs(tau_R) then tau_L else tau_R;
      den := if w_d > 0 then tau_L elseif w_d < 0 then tau_R
        elseif abs(tau_L) >= abs(tau_R) then tau_R else tau_L;
      ratio := if den == 0 then 0 else num/den;
      annotation (Documentation(info="<html><p>The torque bias ratio of a differential: while slipping, the slower axle's torque over the faster one's; while locked, the larger torque over the smaller one (negative for torques of opposite signs, 0 where the divisor is 0).</p></html>"));
    end biasRatio;

    function followSpeed "Returns the speed; its derivative is the given acceleration"
      extends WormGear.Icons.Function;
      input Types.AngularVelocity w "Speed";
      input Types.AngularAcceleration a "Acceleration, der(w)";
      input Real t(final unit="s") "Time";
      output Types.AngularVelocity y "Speed";
    algorithm
      y := w;
      annotation (Documentation(info="<html><p>Returns the speed <code>w</code> and declares <code>a</code> its derivative, so that a prescribed speed with a known acceleration is never differentiated numerically.</p></html>"),
        derivative(noDerivative=w, noDerivative=a) = followSpeed_der,
        InlineAfterIndexReduction=true);
    end followSpeed;

    function followSpeed_der "Derivative of followSpeed"
      extends WormGear.Icons.Function;
      input Types.AngularVelocity w "Speed";
      input Types.AngularAcceleration a "Acceleration, der(w)";
      input Real t(final unit="s") "Time";
      input Real dt(final unit="1") "Derivative of time";
      output Types.AngularAcceleration dy "Derivative of the speed";
    algorithm
      dy := a*dt;
      annotation (Documentation(info="<html><p>The derivative of <a href=\"modelica://WormGear.Functions.followSpeed\">followSpeed</a>: the given acceleration.</p></html>"));
    end followSpeed_der;
    annotation (Documentation(info="<html><p>The efficiencies of a thread with friction, the smooth mesh law and its slopes, the reserves and directions of the limit law's modes, table interpolation and the range checks the asserts use.</p></html>"));
  end Functions;

  package Constants "Mathematical constants"
    extends WormGear.Icons.Package;
    constant Real pi = 3.14159265358979323846 "Ratio of a circle's circumference to its diameter";
    annotation (Documentation(info="<html><p>The one constant the package needs, so that it
depends on no other library.</p></html>"));
  end Constants;

  package Types "SI types and enumerations"
    extends WormGear.Icons.TypesPackage;
    type Angle = Real(final quantity="Angle", final unit="rad", displayUnit="deg")
      annotation (Documentation(info="<html><p>Angle in rad, displayed in deg.</p></html>"));
    type AngularVelocity = Real(final quantity="AngularVelocity", final unit="rad/s")
      annotation (Documentation(info="<html><p>Angular velocity in rad/s.</p></html>"));
    type AngularAcceleration = Real(final quantity="AngularAcceleration", final unit="rad/s2")
      annotation (Documentation(info="<html><p>Angular acceleration in rad/s2.</p></html>"));
    type Torque = Real(final quantity="Torque", final unit="N.m")
      annotation (Documentation(info="<html><p>Torque in N.m.</p></html>"));
    type Inertia = Real(final quantity="MomentOfInertia", final unit="kg.m2")
      annotation (Documentation(info="<html><p>Moment of inertia in kg.m2.</p></html>"));
    type RotationalDampingConstant = Real(final quantity="RotationalDampingConstant", final unit="N.m.s/rad")
      annotation (Documentation(info="<html><p>Viscous coefficient of a bearing in N.m.s/rad: the torque per speed.</p></html>"));
    type Power = Real(final quantity="Power", final unit="W")
      annotation (Documentation(info="<html><p>Power in W.</p></html>"));
    type Energy = Real(final quantity="Energy", final unit="J")
      annotation (Documentation(info="<html><p>Energy in J.</p></html>"));
    type Temperature = Real(final quantity="ThermodynamicTemperature", final unit="K", min=0.0, start=288.15,
      nominal=300, displayUnit="degC") "Absolute temperature"
      annotation (Documentation(info="<html><p>Absolute temperature in K, displayed in degC.</p></html>"));
    type HeatFlowRate = Real(final quantity="Power", final unit="W")
      annotation (Documentation(info="<html><p>Heat flow rate in W.</p></html>"));
    type HeatCapacity = Real(final quantity="HeatCapacity", final unit="J/K")
      annotation (Documentation(info="<html><p>Heat capacity of a thermal mass in J/K.</p></html>"));
    type ThermalConductance = Real(final quantity="ThermalConductance", final unit="W/K")
      annotation (Documentation(info="<html><p>Thermal conductance in W/K.</p></html>"));
    type Efficiency = Real(final quantity="Efficiency", final unit="1")
      annotation (Documentation(info="<html><p>Efficiency, dimensionless; a negative sun-to-worm efficiency marks a self-locking gear.</p></html>"));
    type ThreadType = enumeration(
        RightHand "Right-hand worm: positive worm rotation turns the sun positive",
        LeftHand "Left-hand worm: positive worm rotation turns the sun negative") "Worm thread hand"
      annotation (Documentation(info="<html><p>The hand of the worm thread: it sets the sign of the signed ratio <code>R_WG</code>.</p></html>"));
    type FrictionModel = enumeration(
        NoMeshingLosses "Ideal meshing (viscous bearing losses still apply)",
        ConstantEfficiency "Constant efficiencies, from geometry or given directly",
        TemperatureDependentEfficiency "Efficiencies from temperature tables at the gear temperature; enables the heat port by default")
      "Meshing friction model"
      annotation (Documentation(info="<html><p>How the meshing friction is modelled: none, constant efficiencies, or efficiencies that follow the gear temperature.</p></html>"));
    type FrictionParameterization = enumeration(
        FrictionCoefficientAndGeometry "Efficiencies from friction coefficient, pressure angle and lead angle",
        Efficiencies "Efficiencies eta_WG and eta_GW given directly") "How constant efficiencies are given"
      annotation (Documentation(info="<html><p>How constant efficiencies are given: from the friction coefficient and the thread geometry, or directly.</p></html>"));
    type MeshLaw = enumeration(
        Smooth "Smooth, event-free law (efficiency regularized to unity below p_th); unique for the connected inertias while J_S*g_min + J_P*R^2 > 0",
        Limit "Its limit p_th -> 0 with modes: held at rest within the friction band, worm drives, sun drives; for heavy loads and self-locking")
      "Mesh law of a sun-planet worm gear"
      annotation (Documentation(info="<html><p>The mesh law of a sun-planet worm gear. Smooth: event-free, exact for light loads, but the mesh torque is not unique for heavy inertias on a gear with a low back-driving efficiency. Limit: its limit <code>p_th -&gt; 0</code> with modes and events, unique for every physical load. See <a href=\"modelica://WormGear.UsersGuide.WellPosedness\">Well-posedness</a>.</p></html>"));
    type CaseDrive = enumeration(
        Torque "The case has inertia J_C and is driven by the input tau_case",
        Speed "The case follows the input speed w_case (and acceleration a_case)") "How a differential case is driven"
      annotation (Documentation(info="<html><p>How the case of a Torsen twin is driven: by a torque on its inertia, or by a prescribed speed.</p></html>"));
    annotation (Documentation(info="<html><p>The SI types of the package (the same quantities and units as the MSL's <code>Modelica.Units.SI</code>) and its enumerations.</p></html>"));
  end Types;

  package Icons "Icons"
    extends WormGear.Icons.IconsPackage;

    partial package Package "Icon of a package"
      annotation (Documentation(info="<html><p>The icon every package of WormGear extends.</p></html>"),
        Icon(coordinateSystem(preserveAspectRatio=false), graphics={
            Rectangle(extent={{-100,-100},{100,100}}, lineColor={200,200,200}, fillColor={248,248,248},
              fillPattern=FillPattern.HorizontalCylinder, radius=25),
            Rectangle(extent={{-100,-100},{100,100}}, lineColor={128,128,128}, radius=25)}));
    end Package;

    partial package ExamplesPackage "Icon of a package of examples"
      extends Package;
      annotation (Documentation(info="<html><p>The icon of a package of examples.</p></html>"),
        Icon(graphics={Polygon(points={{-36,60},{64,0},{-36,-60},{-36,60}}, lineColor={75,138,73},
              fillColor={75,138,73}, fillPattern=FillPattern.Solid)}));
    end ExamplesPackage;

    partial package InterfacesPackage "Icon of a package of interfaces"
      extends Package;
      annotation (Documentation(info="<html><p>The icon of a package of connectors and partial classes.</p></html>"),
        Icon(graphics={Ellipse(extent={{-60,30},{0,-30}}, fillColor={95,95,95}, fillPattern=FillPattern.Solid),
            Ellipse(extent={{10,30},{70,-30}}, fillColor={255,255,255}, fillPattern=FillPattern.Solid)}));
    end InterfacesPackage;

    partial package FunctionsPackage "Icon of a package of functions"
      extends Package;
      annotation (Documentation(info="<html><p>The icon of a package of functions.</p></html>"),
        Icon(graphics={Text(extent={{-80,60},{80,-60}}, textString="f")}));
    end FunctionsPackage;

    partial package TypesPackage "Icon of a package of types"
      extends Package;
      annotation (Documentation(info="<html><p>The icon of a package of types.</p></html>"),
        Icon(graphics={Text(extent={{-80,60},{80,-60}}, textString="T")}));
    end TypesPackage;

    partial package IconsPackage "Icon of the package of icons"
      extends Package;
      annotation (Documentation(info="<html><p>The icon of the package of icons.</p></html>"),
        Icon(graphics={Ellipse(extent={{-50,50},{50,-50}}, lineColor={128,128,128})}));
    end IconsPackage;

    partial class Information "Icon of documentation"
      annotation (Documentation(info="<html><p>The icon of a documentation class (the User's Guide).</p></html>"),
        Icon(graphics={Ellipse(extent={{-100,100},{100,-100}}, lineColor={75,138,73},
              fillColor={75,138,73}, fillPattern=FillPattern.Solid),
            Text(extent={{-60,80},{60,-80}}, textString="i", textColor={255,255,255})}));
    end Information;

    partial model Example "Icon of an example"
      annotation (Documentation(info="<html><p>The icon of an example model.</p></html>"),
        Icon(graphics={Ellipse(extent={{-100,100},{100,-100}}, lineColor={75,138,73},
              fillColor={255,255,255}, fillPattern=FillPattern.Solid),
            Polygon(points={{-36,60},{64,0},{-36,-60},{-36,60}}, lineColor={75,138,73},
              fillColor={75,138,73}, fillPattern=FillPattern.Solid)}));
    end Example;

    partial model FMUTwin "Icon of an FMU twin"
      annotation (Icon(graphics={Rectangle(extent={{-100,100},{100,-100}}, lineColor={0,0,127}, fillColor={235,240,255},
              fillPattern=FillPattern.Solid),
            Text(extent={{-90,40},{90,-40}}, textString="FMU", textColor={0,0,127}),
            Text(extent={{-150,150},{150,110}}, textString="%name", textColor={0,0,255})}),
        Documentation(info="<html><p>The icon of a Modelica twin of a native FMU.</p></html>"));
    end FMUTwin;

    partial function Function "Icon of a function"
      annotation (Documentation(info="<html><p>The icon of a function.</p></html>"),
        Icon(graphics={Ellipse(extent={{-100,100},{100,-100}}, lineColor={108,88,49},
              fillColor={255,215,136}, fillPattern=FillPattern.Solid),
            Text(extent={{-80,60},{80,-60}}, textString="f")}));
    end Function;
    annotation (Documentation(info="<html><p>Icons of the package's classes; no equations.</p></html>"));
  end Icons;

  annotation (version="1.0.0", versionDate="2026-12-18",
    Documentation(info="<html>
<p><b>WormGear</b> models the sun-planet worm gear: a planetary set of carrier, worm
(the planet) and sun in which sun and worm mesh as a worm drive, the building block of the
Torsen T-1 differential. The sun can be turned by the worm, by the carrier, or by both.</p>
<ul>
<li><a href=\"modelica://WormGear.Components.SunPlanetWormGear\">Components.SunPlanetWormGear</a>:
exact kinematics, direction-dependent meshing efficiency (worm-to-sun <code>eta_WG</code>,
sun-to-worm <code>eta_GW</code>, negative for self-locking gears) by a smooth event-free law,
viscous bearing losses, constant or geometry-derived or temperature-dependent efficiencies,
and a thermal model with a conditional heat port.</li>
<li><a href=\"modelica://WormGear.Components.TorsenT1\">Components.TorsenT1</a>: two gears
on one case with the worms coupled, the torque-biasing differential.</li>
<li><a href=\"modelica://WormGear.Examples\">Examples</a>: drive, back-drive, self-locking
creep, left-hand thread, viscous losses, thermal warm-up, torque bias, power-flow regimes.</li>
<li><a href=\"modelica://WormGear.FMU\">FMU</a>: models with exactly the interfaces of the
project's FMUs.</li>
</ul>
<p>Flanges and heat ports are plug-compatible with the Modelica Standard Library; the
package itself depends on no other library. See the
<a href=\"modelica://WormGear.UsersGuide\">User's Guide</a> for the sign conventions and the
corrections made to the seed description.</p>
<p><img src=\"modelica://WormGear/Resources/Images/efficiency.png\" alt=\"Mesh factor and efficiencies\"/></p>
<h4>Copyright and license</h4>
<p>Copyright &copy; 2026, The WormGear developers.</p>
<p><i>This Modelica package is free software and the use is completely at your own risk;
it can be redistributed and/or modified under the terms of the BSD 3-Clause license
(SPDX: BSD-3-Clause). For the license text, see
<a href=\"modelica://WormGear.UsersGuide.License\">WormGear.UsersGuide.License</a> or the
file LICENSE shipped with the package.</i></p>
</html>", revisions="<html>
<ul>
<li><i>Unreleased</i>: the heat port without a thermal mass of the gear's own by default
(the MSL's pattern; <code>useThermalMass</code>), <code>Thermal.HeatCapacitor</code>;
<code>TorsenT1</code>'s case flange renamed <code>carrier</code>; sources with
<code>RealInput</code> connectors; <code>IdealGear</code> and
<code>SpeedAndAcceleration</code> removed; the limit law of the mesh
(<code>meshLaw</code>) for heavy loads; a Torsen whose lock cannot hold at the start slips
at once. Models of 1.0.0 are converted by
<code>Resources/Scripts/ConvertWormGear_from_1.0.0.mos</code>.</li>
<li><i>1.0.0, 2026-12-18</i>: first release.</li>
</ul>
<p>CHANGELOG.md, shipped with the package, has the full history.</p>
</html>"),
    conversion(from(version="1.0.0", script="modelica://WormGear/Resources/Scripts/ConvertWormGear_from_1.0.0.mos")));
end WormGear;
