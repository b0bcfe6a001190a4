<?xml version="1.0" encoding="UTF-8"?>

<!-- simbench: built by netconvert from the sources with digest 751222e76316b099 -->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="-500.00,-45.00,900.00,0.00" origBoundary="-500.00,-45.00,900.00,0.00" projParameter="!"/>

    <edge id=":lane_drop_0" function="internal">
        <lane id=":lane_drop_0_0" index="0" speed="27.50" length="8.27" shape="246.00,-8.00 248.46,-7.50 250.00,-6.40 251.54,-5.30 254.00,-4.80"/>
        <lane id=":lane_drop_0_1" index="1" speed="30.00" length="8.27" shape="246.00,-4.80 254.00,-4.80"/>
        <lane id=":lane_drop_0_2" index="2" speed="30.00" length="8.27" shape="246.00,-1.60 254.00,-1.60"/>
    </edge>
    <edge id=":merge_0" function="internal">
        <lane id=":merge_0_0" index="0" speed="23.50" length="3.15" shape="-1.54,-7.20 -0.64,-7.28 -0.04,-7.56 0.55,-7.86 1.46,-8.00"/>
    </edge>
    <edge id=":merge_1" function="internal">
        <lane id=":merge_1_0" index="0" speed="30.00" length="3.00" shape="-1.54,-4.80 1.46,-4.80"/>
        <lane id=":merge_1_1" index="1" speed="30.00" length="3.00" shape="-1.54,-1.60 1.46,-1.60"/>
    </edge>

    <edge id="hw_acc" from="merge" to="lane_drop" priority="3">
        <lane id="hw_acc_0" index="0" speed="25.00" length="244.54" acceleration="1" shape="1.46,-8.00 246.00,-8.00">
            <param key="simbench.type" value="ramp"/>
        </lane>
        <lane id="hw_acc_1" index="1" speed="30.00" length="244.54" shape="1.46,-4.80 246.00,-4.80"/>
        <lane id="hw_acc_2" index="2" speed="30.00" length="244.54" shape="1.46,-1.60 246.00,-1.60"/>
    </edge>
    <edge id="hw_in" from="hw_start" to="merge" priority="3">
        <lane id="hw_in_0" index="0" speed="30.00" length="498.46" shape="-500.00,-4.80 -1.54,-4.80"/>
        <lane id="hw_in_1" index="1" speed="30.00" length="498.46" shape="-500.00,-1.60 -1.54,-1.60"/>
    </edge>
    <edge id="hw_out" from="lane_drop" to="hw_end" priority="3">
        <lane id="hw_out_0" index="0" speed="30.00" length="646.00" shape="254.00,-4.80 900.00,-4.80"/>
        <lane id="hw_out_1" index="1" speed="30.00" length="646.00" shape="254.00,-1.60 900.00,-1.60"/>
    </edge>
    <edge id="ramp" from="ramp_start" to="merge" priority="1" spreadType="center" shape="-300.00,-45.00 -150.00,-45.00 -139.62,-44.38 -129.23,-42.64 -118.85,-40.00 -108.46,-36.65 -98.08,-32.79 -87.69,-28.63 -77.31,-24.37 -66.92,-20.21 -56.54,-16.35 -46.15,-13.00 -35.77,-10.36 -25.38,-8.62 -15.00,-8.00">
        <lane id="ramp_0" index="0" speed="22.00" length="304.36" shape="-300.00,-45.00 -150.00,-45.00 -139.62,-44.38 -129.23,-42.64 -118.85,-40.00 -108.46,-36.65 -98.08,-32.79 -87.69,-28.63 -77.31,-24.37 -66.92,-20.21 -56.54,-16.35 -46.15,-13.00 -35.77,-10.36 -25.38,-8.62 -1.54,-7.20">
            <param key="simbench.type" value="ramp"/>
        </lane>
    </edge>

    <junction id="hw_end" type="dead_end" x="900.00" y="0.00" incLanes="hw_out_0 hw_out_1" intLanes="" shape="900.00,-6.40 900.00,0.00"/>
    <junction id="hw_start" type="dead_end" x="-500.00" y="0.00" incLanes="" intLanes="" shape="-500.00,0.00 -500.00,-6.40"/>
    <junction id="lane_drop" type="zipper" x="250.00" y="0.00" incLanes="hw_acc_0 hw_acc_1 hw_acc_2" intLanes=":lane_drop_0_0 :lane_drop_0_1 :lane_drop_0_2" shape="254.00,0.00 254.00,-6.40 250.97,-7.23 249.03,-8.77 247.79,-9.36 246.00,-9.60 246.00,0.00">
        <request index="0" response="010" foes="010" cont="0"/>
        <request index="1" response="001" foes="001" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="merge" type="priority" x="0.00" y="0.00" incLanes="ramp_0 hw_in_0 hw_in_1" intLanes=":merge_0_0 :merge_1_0 :merge_1_1" shape="1.46,0.00 1.46,-9.60 0.33,-9.37 -0.04,-9.16 -0.42,-8.97 -0.89,-8.83 -1.54,-8.80 -1.54,0.00">
        <request index="0" response="000" foes="000" cont="0"/>
        <request index="1" response="000" foes="000" cont="0"/>
        <request index="2" response="000" foes="000" cont="0"/>
    </junction>
    <junction id="ramp_start" type="dead_end" x="-300.00" y="-45.00" incLanes="" intLanes="" shape="-300.00,-43.40 -300.00,-46.60"/>

    <connection from="hw_acc" to="hw_out" fromLane="0" toLane="0" via=":lane_drop_0_0" dir="s" state="Z"/>
    <connection from="hw_acc" to="hw_out" fromLane="1" toLane="0" via=":lane_drop_0_1" dir="s" state="Z"/>
    <connection from="hw_acc" to="hw_out" fromLane="2" toLane="1" keepClear="0" via=":lane_drop_0_2" dir="s" state="M"/>
    <connection from="hw_in" to="hw_acc" fromLane="0" toLane="1" via=":merge_1_0" dir="s" state="M"/>
    <connection from="hw_in" to="hw_acc" fromLane="1" toLane="2" via=":merge_1_1" dir="s" state="M"/>
    <connection from="ramp" to="hw_acc" fromLane="0" toLane="0" via=":merge_0_0" dir="s" state="M"/>

    <connection from=":lane_drop_0" to="hw_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":lane_drop_0" to="hw_out" fromLane="1" toLane="0" dir="s" state="M"/>
    <connection from=":lane_drop_0" to="hw_out" fromLane="2" toLane="1" dir="s" state="M"/>
    <connection from=":merge_0" to="hw_acc" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":merge_1" to="hw_acc" fromLane="0" toLane="1" dir="s" state="M"/>
    <connection from=":merge_1" to="hw_acc" fromLane="1" toLane="2" dir="s" state="M"/>

</net>
