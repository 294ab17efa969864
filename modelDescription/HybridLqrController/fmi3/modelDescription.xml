<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="HybridLqrController" instantiationToken="{45f6b1e1-c799-8e16-7bbe-77a629eca40f}" description="Hybrid LQR of Lorentz-augmented formation flight: specific-charge command (Lorentz force) and impulsive thrusts; Cartesian (Vatankhahghadim &amp; Damaren 2017) or mean-element (Sobiesiak &amp; Damaren 2015) formulation" author="The lorentz_formation contributors" version="0.1.0" copyright="Copyright (c) 2026 The lorentz_formation contributors" license="MIT OR Apache-2.0" generationTool="lorentz_formation 0.1.0" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="HybridLqrController" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true" canSerializeFMUState="true" hasEventMode="true" mightReturnEarlyFromDoStep="true"/>
  <UnitDefinitions>
    <Unit name="1"/>
    <Unit name="C/kg"><BaseUnit kg="-1" s="1" A="1"/></Unit>
    <Unit name="T"><BaseUnit kg="1" s="-2" A="-1"/></Unit>
    <Unit name="d"><BaseUnit s="1" factor="86400"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m3/s2"><BaseUnit m="3" s="-2"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/><DisplayUnit name="deg" factor="57.29577951308232"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/><DisplayUnit name="deg/s" factor="57.29577951308232"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Initialization, impulses and other events"/>
    <Category name="logStatusWarning" description="Messages with status Warning"/>
    <Category name="logStatusDiscard" description="Messages with status Discard"/>
    <Category name="logStatusError" description="Messages with status Error"/>
    <Category name="logStatusFatal" description="Messages with status Fatal"/>
    <Category name="logAll" description="All messages"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="59438.0" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="96" description="Simulation time" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="chief_a" valueReference="0" description="Chief nominal initial semimajor axis" causality="parameter" variability="fixed" initial="exact" unit="m" start="7092000.0"/>
    <Float64 name="chief_e" valueReference="1" description="Chief nominal initial eccentricity (0 &lt;= e &lt; 1)" causality="parameter" variability="fixed" initial="exact" unit="1" min="0.0" max="0.99" start="0.1"/>
    <Float64 name="chief_i" valueReference="2" description="Chief nominal initial inclination" causality="parameter" variability="fixed" initial="exact" unit="rad" displayUnit="deg" min="0.0" max="3.141592653589793" start="0.0"/>
    <Float64 name="chief_raan" valueReference="3" description="Chief nominal initial right ascension of the ascending node" causality="parameter" variability="fixed" initial="exact" unit="rad" displayUnit="deg" start="0.7853981633974483"/>
    <Float64 name="chief_argp" valueReference="4" description="Chief nominal initial argument of perigee" causality="parameter" variability="fixed" initial="exact" unit="rad" displayUnit="deg" start="0.7853981633974483"/>
    <Float64 name="chief_M0" valueReference="5" description="Chief nominal mean anomaly at t = 0 (0: t = 0 is the perigee passage)" causality="parameter" variability="fixed" initial="exact" unit="rad" displayUnit="deg" start="0.0"/>
    <Float64 name="mu" valueReference="6" description="Earth gravitational parameter mu (eq. 6)" causality="parameter" variability="fixed" initial="exact" unit="m3/s2" start="398600000000000.0"/>
    <Float64 name="R_e" valueReference="7" description="Earth equatorial radius R_e: J2 reference radius (eq. 8) and the surface of the perigee check" causality="parameter" variability="fixed" initial="exact" unit="m" start="6378000.0"/>
    <Float64 name="J2" valueReference="8" description="Second zonal harmonic J2 of the Earth's gravity (eq. 8; in the controller: the secular drift of the nominal orbit of each receding-horizon window, and formulation 1's mean-element map and drift)" causality="parameter" variability="fixed" initial="exact" unit="1" start="0.001083"/>
    <Float64 name="omega_E" valueReference="9" description="Earth rotation rate (field co-rotation and v_rel = v - omega_E x r)" causality="parameter" variability="fixed" initial="exact" unit="rad/s" displayUnit="deg/s" start="7.2921159e-5"/>
    <Float64 name="B0" valueReference="10" description="Dipole field strength at the magnetic equator on the reference sphere (default DGRF 1975: 30696 nT)" causality="parameter" variability="fixed" initial="exact" unit="T" start="3.0696e-5"/>
    <Float64 name="R_B" valueReference="11" description="Reference radius of the dipole field (IGRF: 6371.2 km)" causality="parameter" variability="fixed" initial="exact" unit="m" start="6371200.0"/>
    <Float64 name="dipole_coelevation" valueReference="12" description="Coelevation of the dipole axis (southern-pointing, direction of g11, h11, g10) in the Earth-fixed frame (DGRF 1975: 168.7 deg)" causality="parameter" variability="fixed" initial="exact" unit="rad" displayUnit="deg" start="2.9443704481144337"/>
    <Float64 name="dipole_longitude" valueReference="13" description="East longitude of the dipole axis in the Earth-fixed frame (DGRF 1975: 109.5 deg)" causality="parameter" variability="fixed" initial="exact" unit="rad" displayUnit="deg" start="1.911135530933791"/>
    <Float64 name="greenwich_angle0" valueReference="14" description="Greenwich sidereal angle at t = 0 (without start_epoch_jd: the Earth-fixed frame turns by greenwich_angle0 + omega_E t)" causality="parameter" variability="fixed" initial="exact" unit="rad" displayUnit="deg" start="0.0"/>
    <Float64 name="start_epoch_jd" valueReference="15" description="Absolute epoch of t = 0 as a Julian date in UTC (0 = none, the default), carried as a Real because the variable table has no String type (an f64 Julian date resolves about 40 us). When set: the Earth rotation angle is the IAU 2000 ERA of the epoch + t (IERS Conventions 2010 eq. 5.15, UT1 = UTC) instead of greenwich_angle0 + omega_E t (so greenwich_angle0 must stay 0), and IGRF-14 takes the Gauss coefficients of the epoch's decimal year, evaluated once at initialization (the secular variation over the run is neglected); plant: field_model = 1 needs it; controller: used only with field_from_igrf. Must lie in 1900.0-2030.0 (JD 2415020.5-2462502.5), the validity of IGRF-14" causality="parameter" variability="fixed" initial="exact" unit="d" start="0.0"/>
    <Int64 name="reference" valueReference="16" description="Reference orbit: 0 = circular PCO (eq. 12-13, HCW model with e = 0), 1 = elliptic PCO (eq. 14-16)" causality="parameter" variability="fixed" initial="exact" min="0" max="1" start="1"/>
    <Int64 name="eq16_reading" valueReference="17" description="Eq. 16 reading (reference = 1): 0 = l, e osculating from the measured chief state, angle re-normalized; 1 = l, e of the nominal elements, angle re-normalized; 2 = as printed, cos and sin of eq. 16 with the nominal l, e fed to eq. 14-15 unchanged" causality="parameter" variability="fixed" initial="exact" min="0" max="2" start="1"/>
    <Float64 name="R_pco" valueReference="18" description="Radius of the projected circular orbit" causality="parameter" variability="fixed" initial="exact" unit="m" start="2000.0"/>
    <Float64 name="alpha0" valueReference="19" description="Initial phase of the circular PCO (eq. 12)" causality="parameter" variability="fixed" initial="exact" unit="rad" displayUnit="deg" start="1.5707963267948966"/>
    <Int64 name="impulses_per_orbit" valueReference="20" description="Impulses per orbit, equally spaced (0 = Lorentz only)" causality="parameter" variability="fixed" initial="exact" min="0" max="1000" start="4"/>
    <Float64 name="first_impulse" valueReference="21" description="Time of the first impulse" causality="parameter" variability="fixed" initial="exact" unit="s" start="0.0"/>
    <Float64 name="horizon_orbits" valueReference="22" description="Horizon t_f of the hybrid cost (the window of the receding horizon), in nominal orbital periods" causality="parameter" variability="fixed" initial="exact" unit="1" start="10.0"/>
    <Int64 name="horizon_mode" valueReference="23" description="How the Riccati design meets the run: 0 = automatic (fixed when the stop time is known and within the horizon, else receding), 1 = fixed (one design on [0, t_f]; past t_f, P = S and no impulses), 2 = receding (each window [j t_f, (j+1) t_f] designed backward from S when the run reaches it)" causality="parameter" variability="fixed" initial="exact" min="0" max="2" start="0"/>
    <Float64 name="S_pos" valueReference="24" description="Terminal weight S, position block (S = blockdiag(S_pos 1, S_vel 1), eq. 18)" causality="parameter" variability="fixed" initial="exact" unit="1" start="1000000.0"/>
    <Float64 name="S_vel" valueReference="25" description="Terminal weight S, velocity block" causality="parameter" variability="fixed" initial="exact" unit="1" start="1000000.0"/>
    <Float64 name="Q_ct_pos" valueReference="26" description="Continuous state weight Q_ct, position block" causality="parameter" variability="fixed" initial="exact" unit="1" start="100.0"/>
    <Float64 name="Q_ct_vel" valueReference="27" description="Continuous state weight Q_ct, velocity block" causality="parameter" variability="fixed" initial="exact" unit="1" start="100000.0"/>
    <Float64 name="R_ct" valueReference="28" description="Continuous input weight R_ct (specific charge)" causality="parameter" variability="fixed" initial="exact" unit="1" start="10000000000.0"/>
    <Float64 name="Q_ds_pos" valueReference="29" description="Impulse state weight Q_ds, position block" causality="parameter" variability="fixed" initial="exact" unit="1" start="100.0"/>
    <Float64 name="Q_ds_vel" valueReference="30" description="Impulse state weight Q_ds, velocity block" causality="parameter" variability="fixed" initial="exact" unit="1" start="100000.0"/>
    <Float64 name="R_ds" valueReference="31" description="Impulse input weight R_ds = R_ds 1" causality="parameter" variability="fixed" initial="exact" unit="1" start="10000000000.0"/>
    <Boolean name="gramian_weights" valueReference="32" description="Use the Gramian weights of Sec. 4.4 (Q_ct = gramian_Q_ct Xi_nz Xi_nz^T, Q_ds = gramian_Q_ds Xi_z Xi_z^T) instead of the blocks" causality="parameter" variability="fixed" initial="exact" start="false"/>
    <Float64 name="gramian_Q_ct" valueReference="33" description="Scale of Q_ct with Gramian weights" causality="parameter" variability="fixed" initial="exact" unit="1" start="100000.0"/>
    <Float64 name="gramian_Q_ds" valueReference="34" description="Scale of Q_ds with Gramian weights" causality="parameter" variability="fixed" initial="exact" unit="1" start="400000000000.0"/>
    <Float64 name="gramian_orbits" valueReference="35" description="Interval of the controllability Gramian in orbits (0: the horizon)" causality="parameter" variability="fixed" initial="exact" unit="1" start="0.0"/>
    <Float64 name="riccati_step" valueReference="36" description="Step of the backward Riccati pass (eq. 19a)" causality="parameter" variability="fixed" initial="exact" unit="s" start="1.0"/>
    <Int64 name="riccati_store_every" valueReference="37" description="P(t) is stored every this many Riccati steps (Hermite interpolation between)" causality="parameter" variability="fixed" initial="exact" min="1" max="1000000" start="10"/>
    <Int64 name="riccati_method" valueReference="38" description="Integrator of the backward Riccati pass (eq. 19a): 0 = RK4 (the reference for non-stiff weights), 1 = Radau IIA, fifth order, L-stable (stiff weights, e.g. paper 1 with SI scaling)" causality="parameter" variability="fixed" initial="exact" min="0" max="1" start="0"/>
    <Boolean name="field_from_igrf" valueReference="39" description="Take the design dipole from IGRF-14 at start_epoch_jd (which it needs): B0, coelevation and east longitude of the centred dipole (g10, g11, h11) of the epoch's decimal year, R_B = 6371.2 km, and the Greenwich angle at t = 0 from the IAU 2000 Earth rotation angle of the epoch, so that the design matches a plant with field_model = 1 and the same epoch to first order; B0, R_B, dipole_coelevation, dipole_longitude and greenwich_angle0 then stay at their defaults" causality="parameter" variability="fixed" initial="exact" start="false"/>
    <Int64 name="formulation" valueReference="40" description="Control formulation: 0 = Cartesian hybrid LQR (Vatankhahghadim &amp; Damaren 2017), 1 = mean-element asymptotic LQR (Sobiesiak &amp; Damaren 2015; chief_* are then mean elements)" causality="parameter" variability="fixed" initial="exact" min="0" max="1" start="0"/>
    <Float64 name="dz_a" valueReference="41" description="Reference differential mean semimajor axis (formulation 1, paper 1 Table 1)" causality="parameter" variability="fixed" initial="exact" unit="m" start="0.0"/>
    <Float64 name="dz_i" valueReference="42" description="Reference differential mean inclination (formulation 1)" causality="parameter" variability="fixed" initial="exact" unit="rad" displayUnit="deg" start="0.0"/>
    <Float64 name="dz_raan" valueReference="43" description="Reference differential mean RAAN (formulation 1)" causality="parameter" variability="fixed" initial="exact" unit="rad" displayUnit="deg" start="0.0"/>
    <Float64 name="dz_q1" valueReference="44" description="Reference differential mean q1 = e cos(omega) (formulation 1)" causality="parameter" variability="fixed" initial="exact" unit="1" start="0.0"/>
    <Float64 name="dz_q2" valueReference="45" description="Reference differential mean q2 = e sin(omega) (formulation 1)" causality="parameter" variability="fixed" initial="exact" unit="1" start="0.0"/>
    <Float64 name="dz_lambda" valueReference="46" description="Reference differential mean latitude lambda = M + omega (formulation 1)" causality="parameter" variability="fixed" initial="exact" unit="rad" displayUnit="deg" start="0.0"/>
    <Float64 name="me_Q" valueReference="47" description="State weight Q = me_Q 1 on the controllable coordinates (formulation 1, eq. 20)" causality="parameter" variability="fixed" initial="exact" unit="1" start="50000000.0"/>
    <Float64 name="me_R" valueReference="48" description="Input weight R (formulation 1, eq. 19-21)" causality="parameter" variability="fixed" initial="exact" unit="1" start="1000.0"/>
    <Int64 name="me_scaling" valueReference="49" description="State scaling of the Gramian (formulation 1): 0 = delta a / a, 1 = SI (delta a in m)" causality="parameter" variability="fixed" initial="exact" min="0" max="1" start="0"/>
    <Float64 name="me_R_k" valueReference="50" description="Impulse weight R_k = me_R_k 1 of the continuous/impulsive law (formulation 1 with impulses, eq. 22-23)" causality="parameter" variability="fixed" initial="exact" unit="1" start="100000000.0"/>
    <Float64 name="me_gramian_orbits" valueReference="51" description="Gramian and averaging interval in orbits (formulation 1; 0 = the synodic period)" causality="parameter" variability="fixed" initial="exact" unit="1" start="0.0"/>
    <Float64 name="rho_x" valueReference="52" description="Measured deputy position relative to the chief, Hill frame, x component" causality="input" variability="continuous" unit="m" start="0.0"/>
    <Float64 name="rho_y" valueReference="53" description="Measured deputy position relative to the chief, Hill frame, y component" causality="input" variability="continuous" unit="m" start="0.0"/>
    <Float64 name="rho_z" valueReference="54" description="Measured deputy position relative to the chief, Hill frame, z component" causality="input" variability="continuous" unit="m" start="0.0"/>
    <Float64 name="rhodot_x" valueReference="55" description="Measured deputy velocity relative to the chief, Hill frame, x component" causality="input" variability="continuous" unit="m/s" start="0.0"/>
    <Float64 name="rhodot_y" valueReference="56" description="Measured deputy velocity relative to the chief, Hill frame, y component" causality="input" variability="continuous" unit="m/s" start="0.0"/>
    <Float64 name="rhodot_z" valueReference="57" description="Measured deputy velocity relative to the chief, Hill frame, z component" causality="input" variability="continuous" unit="m/s" start="0.0"/>
    <Float64 name="r_c_x" valueReference="58" description="Measured chief position, ECI, x component" causality="input" variability="continuous" unit="m" start="0.0"/>
    <Float64 name="r_c_y" valueReference="59" description="Measured chief position, ECI, y component" causality="input" variability="continuous" unit="m" start="0.0"/>
    <Float64 name="r_c_z" valueReference="60" description="Measured chief position, ECI, z component" causality="input" variability="continuous" unit="m" start="0.0"/>
    <Float64 name="v_c_x" valueReference="61" description="Measured chief velocity, ECI, x component" causality="input" variability="continuous" unit="m/s" start="0.0"/>
    <Float64 name="v_c_y" valueReference="62" description="Measured chief velocity, ECI, y component" causality="input" variability="continuous" unit="m/s" start="0.0"/>
    <Float64 name="v_c_z" valueReference="63" description="Measured chief velocity, ECI, z component" causality="input" variability="continuous" unit="m/s" start="0.0"/>
    <Float64 name="r_d_x" valueReference="64" description="Measured deputy position, ECI (used by formulation 1), x component" causality="input" variability="continuous" unit="m" start="0.0"/>
    <Float64 name="r_d_y" valueReference="65" description="Measured deputy position, ECI (used by formulation 1), y component" causality="input" variability="continuous" unit="m" start="0.0"/>
    <Float64 name="r_d_z" valueReference="66" description="Measured deputy position, ECI (used by formulation 1), z component" causality="input" variability="continuous" unit="m" start="0.0"/>
    <Float64 name="v_d_x" valueReference="67" description="Measured deputy velocity, ECI (used by formulation 1), x component" causality="input" variability="continuous" unit="m/s" start="0.0"/>
    <Float64 name="v_d_y" valueReference="68" description="Measured deputy velocity, ECI (used by formulation 1), y component" causality="input" variability="continuous" unit="m/s" start="0.0"/>
    <Float64 name="v_d_z" valueReference="69" description="Measured deputy velocity, ECI (used by formulation 1), z component" causality="input" variability="continuous" unit="m/s" start="0.0"/>
    <Float64 name="next_impulse_time" valueReference="70" description="Time of the next impulse after this point (when none is left: the end of the design window; the largest double for the asymptotic LQR, which has no horizon)" causality="output" variability="discrete" initial="calculated" unit="s"/>
    <Float64 name="q_m" valueReference="71" description="Commanded specific charge (eq. 20a), with P(t+) and the post-impulse error at an impulse time" causality="output" variability="continuous" initial="calculated" unit="C/kg"/>
    <Float64 name="dv_x" valueReference="72" description="Commanded impulse in the Hill frame (eq. 20b); non-zero only at the communication point of an impulse, x component" causality="output" variability="discrete" initial="calculated" unit="m/s"/>
    <Float64 name="dv_y" valueReference="73" description="Commanded impulse in the Hill frame (eq. 20b); non-zero only at the communication point of an impulse, y component" causality="output" variability="discrete" initial="calculated" unit="m/s"/>
    <Float64 name="dv_z" valueReference="74" description="Commanded impulse in the Hill frame (eq. 20b); non-zero only at the communication point of an impulse, z component" causality="output" variability="discrete" initial="calculated" unit="m/s"/>
    <Int64 name="impulse_count" valueReference="75" description="Number of impulses commanded so far, including one at this point (wire to the plant's impulse_count)" causality="output" variability="discrete" initial="calculated"/>
    <Float64 name="e_pos_x" valueReference="76" description="Tracking error rho - rho_ref (eq. 17), before any impulse at this point, x component" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="e_pos_y" valueReference="77" description="Tracking error rho - rho_ref (eq. 17), before any impulse at this point, y component" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="e_pos_z" valueReference="78" description="Tracking error rho - rho_ref (eq. 17), before any impulse at this point, z component" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="e_vel_x" valueReference="79" description="Tracking error rhodot - rhodot_ref (eq. 17), before any impulse at this point, x component" causality="output" variability="continuous" initial="calculated" unit="m/s"/>
    <Float64 name="e_vel_y" valueReference="80" description="Tracking error rhodot - rhodot_ref (eq. 17), before any impulse at this point, y component" causality="output" variability="continuous" initial="calculated" unit="m/s"/>
    <Float64 name="e_vel_z" valueReference="81" description="Tracking error rhodot - rhodot_ref (eq. 17), before any impulse at this point, z component" causality="output" variability="continuous" initial="calculated" unit="m/s"/>
    <Float64 name="rho_ref_x" valueReference="82" description="Reference relative position (eq. 12 or 14), Hill frame, x component" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="rho_ref_y" valueReference="83" description="Reference relative position (eq. 12 or 14), Hill frame, y component" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="rho_ref_z" valueReference="84" description="Reference relative position (eq. 12 or 14), Hill frame, z component" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="rhodot_ref_x" valueReference="85" description="Reference relative velocity (eq. 13 or 15), Hill frame, x component" causality="output" variability="continuous" initial="calculated" unit="m/s"/>
    <Float64 name="rhodot_ref_y" valueReference="86" description="Reference relative velocity (eq. 13 or 15), Hill frame, y component" causality="output" variability="continuous" initial="calculated" unit="m/s"/>
    <Float64 name="rhodot_ref_z" valueReference="87" description="Reference relative velocity (eq. 13 or 15), Hill frame, z component" causality="output" variability="continuous" initial="calculated" unit="m/s"/>
    <Float64 name="J_running" valueReference="88" description="Hybrid cost of eq. 18 accrued so far (trapezoid over communication points), without the terminal term" causality="output" variability="continuous" initial="calculated" unit="1"/>
    <Float64 name="J" valueReference="89" description="J_running plus the terminal term 1/2 e^T S e at this point (equals eq. 18 at t_f)" causality="output" variability="continuous" initial="calculated" unit="1"/>
    <Float64 name="x_a" valueReference="90" description="Mean-element error x = (z_d - z_c) - dz_r, semimajor axis (formulation 1, eq. 7)" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="x_i" valueReference="91" description="Mean-element error, inclination (formulation 1)" causality="output" variability="continuous" initial="calculated" unit="rad" displayUnit="deg"/>
    <Float64 name="x_raan" valueReference="92" description="Mean-element error, RAAN (formulation 1)" causality="output" variability="continuous" initial="calculated" unit="rad" displayUnit="deg"/>
    <Float64 name="x_q1" valueReference="93" description="Mean-element error, q1 (formulation 1)" causality="output" variability="continuous" initial="calculated" unit="1"/>
    <Float64 name="x_q2" valueReference="94" description="Mean-element error, q2 (formulation 1)" causality="output" variability="continuous" initial="calculated" unit="1"/>
    <Float64 name="x_lambda" valueReference="95" description="Mean-element error, mean latitude (formulation 1)" causality="output" variability="continuous" initial="calculated" unit="rad" displayUnit="deg"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="70" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <Output valueReference="71" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <Output valueReference="72" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <Output valueReference="73" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <Output valueReference="74" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <Output valueReference="75" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <Output valueReference="76" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <Output valueReference="77" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <Output valueReference="78" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <Output valueReference="79" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <Output valueReference="80" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <Output valueReference="81" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <Output valueReference="82" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <Output valueReference="83" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <Output valueReference="84" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <Output valueReference="85" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <Output valueReference="86" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <Output valueReference="87" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <Output valueReference="88" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <Output valueReference="89" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <Output valueReference="90" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <Output valueReference="91" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <Output valueReference="92" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <Output valueReference="93" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <Output valueReference="94" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <Output valueReference="95" dependencies="52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="70" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="71" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="72" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="73" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="74" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="75" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="76" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="77" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="78" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="79" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="80" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="81" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="82" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="83" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="84" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="85" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="86" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="87" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="88" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="89" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="90" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="91" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="92" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="93" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="94" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
    <InitialUnknown valueReference="95" dependencies="0 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69"/>
  </ModelStructure>
</fmiModelDescription>
