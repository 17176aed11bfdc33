% Shared resources of the lunar CubeSat transfer (included by the scripts in this folder).
%
% 14 kg 6U CubeSat, one 1 mN electric thruster. Mass is held constant (DecrementMass = false):
% the paper converts every finite burn with dV = T dt / m, m = 14 kg, and a constant mass keeps
% the forward and the backward (from the DRO) legs independent of each other's fuel use.
% Design model: Earth, Moon and Sun point masses from DE421 (as the feasibility study).

Create Spacecraft Sat;
Sat.DateFormat = UTCGregorian;
Sat.Epoch = '16 Nov 2022 12:30:00.000';       % deployment: TLI 08:30 UTC + 4 h
Sat.CoordinateSystem = EarthMJ2000Eq;
Sat.X = -57700;
Sat.Y = 7165;
Sat.Z = -24548;
Sat.VX = -3.029;
Sat.VY = -0.729;
Sat.VZ = -0.904;
Sat.DryMass = 13;
Sat.Tanks = {Xenon};
Sat.Thrusters = {EP_Earth, EP_Luna};

Create ElectricTank Xenon;
Xenon.FuelMass = 1;

% Thruster pointed in VNB axes about the Earth (pre-flyby and Sun-Earth L1 burns)
Create ElectricThruster EP_Earth;
EP_Earth.CoordinateSystem = Local;
EP_Earth.Origin = Earth;
EP_Earth.Axes = VNB;
EP_Earth.ThrustDirection1 = 1;
EP_Earth.ThrustDirection2 = 0;
EP_Earth.ThrustDirection3 = 0;
EP_Earth.ThrustModel = ConstantThrustAndIsp;
EP_Earth.ConstantThrust = 0.001;              % N
EP_Earth.Isp = 1500;                          % s (unused: DecrementMass = false)
EP_Earth.DecrementMass = false;
EP_Earth.Tank = {Xenon};

% The same engine pointed in VNB axes about the Moon (DRO insertion: against the Moon-relative velocity)
Create ElectricThruster EP_Luna;
EP_Luna.CoordinateSystem = Local;
EP_Luna.Origin = Luna;
EP_Luna.Axes = VNB;
EP_Luna.ThrustDirection1 = -1;
EP_Luna.ThrustDirection2 = 0;
EP_Luna.ThrustDirection3 = 0;
EP_Luna.ThrustModel = ConstantThrustAndIsp;
EP_Luna.ConstantThrust = 0.001;
EP_Luna.Isp = 1500;
EP_Luna.DecrementMass = false;
EP_Luna.Tank = {Xenon};

Create FiniteBurn EarthBurn;
EarthBurn.Thrusters = {EP_Earth};
Create FiniteBurn DROBurn;
DROBurn.Thrusters = {EP_Luna};

Create ForceModel EMS;
EMS.CentralBody = Earth;
EMS.PointMasses = {Earth, Luna, Sun};

Create Propagator Prop;
Prop.FM = EMS;
Prop.Type = RungeKutta89;
Prop.Accuracy = 1e-11;
Prop.InitialStepSize = 60;
Prop.MaxStep = 86400;
