% The legs of the minimum-fuel design, one pass (included in every solver body of
% design_sequence.inc and once before them): forward from deployment to node 1, node k -> k + 1
% through NSub burn segments, backward from the DRO to node NNode. Miss(i, 1..6) is the
% mismatch at node i (i = 1..NNode: the leg arriving there; NNode + 1: the backward leg at the
% last node) in the design's units: position / PosScale km, velocity * VelScale km/s.

% forward leg: deployment -> pre-flyby burn -> lunar flyby -> the first node
Fw = Sat;
Propagate 'To the pre-flyby burn' DProp(Fw) {Fw.ElapsedDays = PreStart};
Fw.EP_Earth.ThrustDirection1 = cos(PreEl) * cos(PreAz);
Fw.EP_Earth.ThrustDirection2 = cos(PreEl) * sin(PreAz);
Fw.EP_Earth.ThrustDirection3 = sin(PreEl);
BeginFiniteBurn EarthBurn(Fw);
Propagate 'Pre-flyby burn' DProp(Fw) {Fw.ElapsedDays = PreDur};
EndFiniteBurn EarthBurn(Fw);
Propagate 'To the flyby' DProp(Fw) {Fw.Luna.Periapsis};
FlybyAlt = Fw.Luna.Altitude;
Propagate 'To the first node' DProp(Fw) {Fw.TDBModJulian = T0 + TFirst};
Miss(1, 1) = (Fw.X - Node(1, 1)) / PosScale;
Miss(1, 2) = (Fw.Y - Node(1, 2)) / PosScale;
Miss(1, 3) = (Fw.Z - Node(1, 3)) / PosScale;
Miss(1, 4) = (Fw.VX - Node(1, 4)) * VelScale;
Miss(1, 5) = (Fw.VY - Node(1, 5)) * VelScale;
Miss(1, 6) = (Fw.VZ - Node(1, 6)) * VelScale;

% node k -> node k + 1 through NSub segments (full thrust for Dur(q) days, then coast)
For k = 1:NNode - 1
   Seg.TDBModJulian = T0 + NodeDay(k, 1);
   Seg.X = Node(k, 1);
   Seg.Y = Node(k, 2);
   Seg.Z = Node(k, 3);
   Seg.VX = Node(k, 4);
   Seg.VY = Node(k, 5);
   Seg.VZ = Node(k, 6);
   For j = 1:NSub
      q = (k - 1) * NSub + j;
      Seg.EP_Design.ThrustDirection1 = cos(El(q, 1)) * cos(Az(q, 1));
      Seg.EP_Design.ThrustDirection2 = cos(El(q, 1)) * sin(Az(q, 1));
      Seg.EP_Design.ThrustDirection3 = sin(El(q, 1));
      BeginFiniteBurn SegBurn(Seg);
      Propagate 'Segment burn' DProp(Seg) {Seg.ElapsedDays = Dur(q, 1)};
      EndFiniteBurn SegBurn(Seg);
      Propagate 'Segment coast' DProp(Seg) {Seg.TDBModJulian = T0 + NodeDay(k, 1) + j * H};
   EndFor;
   Miss(k + 1, 1) = (Seg.X - Node(k + 1, 1)) / PosScale;
   Miss(k + 1, 2) = (Seg.Y - Node(k + 1, 2)) / PosScale;
   Miss(k + 1, 3) = (Seg.Z - Node(k + 1, 3)) / PosScale;
   Miss(k + 1, 4) = (Seg.VX - Node(k + 1, 4)) * VelScale;
   Miss(k + 1, 5) = (Seg.VY - Node(k + 1, 5)) * VelScale;
   Miss(k + 1, 6) = (Seg.VZ - Node(k + 1, 6)) * VelScale;
EndFor;

% backward leg: the DRO reference state -> ArrShift days along the DRO (the arrival) -> the
% insertion burn backward (braking, VNB-Moon -V; BackProp keeps the forward-time thrust) -> the last node
Bw = DRO;
Propagate 'Along the DRO to the arrival' DProp(Bw) {Bw.ElapsedDays = ArrShift};
ArrEpoch = Bw.TDBModJulian;
BeginFiniteBurn DROBurn(Bw);
Propagate 'DRO insertion backward' BackProp DProp(Bw) {Bw.ElapsedDays = -DRODur};
EndFiniteBurn DROBurn(Bw);
Propagate 'Backward to the last node' BackProp DProp(Bw) {Bw.TDBModJulian = T0 + NodeDay(NNode, 1)};
Miss(NNode + 1, 1) = (Bw.X - Node(NNode, 1)) / PosScale;
Miss(NNode + 1, 2) = (Bw.Y - Node(NNode, 2)) / PosScale;
Miss(NNode + 1, 3) = (Bw.Z - Node(NNode, 3)) / PosScale;
Miss(NNode + 1, 4) = (Bw.VX - Node(NNode, 4)) * VelScale;
Miss(NNode + 1, 5) = (Bw.VY - Node(NNode, 5)) * VelScale;
Miss(NNode + 1, 6) = (Bw.VZ - Node(NNode, 6)) * VelScale;

% total thrust-on time of the burns the design chooses (days)
BurnDays = PreDur;
For q = 1:(NNode - 1) * NSub
   BurnDays = BurnDays + Dur(q, 1);
EndFor;
