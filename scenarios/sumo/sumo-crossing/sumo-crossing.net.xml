<?xml version="1.0" encoding="UTF-8"?>

<!-- simbench: built by netconvert from the sources with digest 5407c56a8fbfc30f -->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="0.00,0.00" convBoundary="-200.00,-200.00,200.00,200.00" origBoundary="-200.00,-200.00,200.00,200.00" projParameter="!"/>

    <edge id=":center_0" function="internal">
        <lane id=":center_0_0" index="0" speed="6.51" length="9.03" shape="-4.80,7.20 -5.15,4.75 -6.20,3.00 -7.95,1.95 -10.40,1.60"/>
    </edge>
    <edge id=":center_1" function="internal">
        <lane id=":center_1_0" index="0" speed="13.89" length="14.40" shape="-4.80,7.20 -4.80,-7.20"/>
        <lane id=":center_1_1" index="1" speed="13.89" length="14.40" shape="-1.60,7.20 -1.60,-7.20"/>
    </edge>
    <edge id=":center_3" function="internal">
        <lane id=":center_3_0" index="0" speed="8.67" length="16.85" shape="-1.60,7.20 -0.85,3.35 1.40,0.60 5.15,-1.05 10.40,-1.60"/>
    </edge>
    <edge id=":center_4" function="internal">
        <lane id=":center_4_0" index="0" speed="6.51" length="9.03" shape="10.40,1.60 7.95,1.95 6.20,3.00 5.15,4.75 4.80,7.20"/>
    </edge>
    <edge id=":center_5" function="internal">
        <lane id=":center_5_0" index="0" speed="13.89" length="20.80" shape="10.40,1.60 -10.40,1.60"/>
    </edge>
    <edge id=":center_6" function="internal">
        <lane id=":center_6_0" index="0" speed="8.67" length="5.56" shape="10.40,1.60 5.15,1.05 4.89,0.94"/>
    </edge>
    <edge id=":center_14" function="internal">
        <lane id=":center_14_0" index="0" speed="8.67" length="11.29" shape="4.89,0.94 1.40,-0.60 -0.85,-3.35 -1.60,-7.20"/>
    </edge>
    <edge id=":center_7" function="internal">
        <lane id=":center_7_0" index="0" speed="6.51" length="9.03" shape="4.80,-7.20 5.15,-4.75 6.20,-3.00 7.95,-1.95 10.40,-1.60"/>
    </edge>
    <edge id=":center_8" function="internal">
        <lane id=":center_8_0" index="0" speed="13.89" length="14.40" shape="4.80,-7.20 4.80,7.20"/>
        <lane id=":center_8_1" index="1" speed="13.89" length="14.40" shape="1.60,-7.20 1.60,7.20"/>
    </edge>
    <edge id=":center_10" function="internal">
        <lane id=":center_10_0" index="0" speed="8.67" length="16.85" shape="1.60,-7.20 0.85,-3.35 -1.40,-0.60 -5.15,1.05 -10.40,1.60"/>
    </edge>
    <edge id=":center_11" function="internal">
        <lane id=":center_11_0" index="0" speed="6.51" length="9.03" shape="-10.40,-1.60 -7.95,-1.95 -6.20,-3.00 -5.15,-4.75 -4.80,-7.20"/>
    </edge>
    <edge id=":center_12" function="internal">
        <lane id=":center_12_0" index="0" speed="13.89" length="20.80" shape="-10.40,-1.60 10.40,-1.60"/>
    </edge>
    <edge id=":center_13" function="internal">
        <lane id=":center_13_0" index="0" speed="8.67" length="5.56" shape="-10.40,-1.60 -5.15,-1.05 -4.89,-0.94"/>
    </edge>
    <edge id=":center_15" function="internal">
        <lane id=":center_15_0" index="0" speed="8.67" length="11.29" shape="-4.89,-0.94 -1.40,0.60 0.85,3.35 1.60,7.20"/>
    </edge>

    <edge id="e_in" from="east" to="center" priority="3">
        <lane id="e_in_0" index="0" speed="13.89" length="189.60" shape="200.00,1.60 10.40,1.60"/>
    </edge>
    <edge id="e_out" from="center" to="east" priority="3">
        <lane id="e_out_0" index="0" speed="13.89" length="189.60" shape="10.40,-1.60 200.00,-1.60"/>
    </edge>
    <edge id="n_in" from="north" to="center" priority="1">
        <lane id="n_in_0" index="0" speed="13.89" length="192.80" shape="-4.80,200.00 -4.80,7.20"/>
        <lane id="n_in_1" index="1" speed="13.89" length="192.80" shape="-1.60,200.00 -1.60,7.20"/>
    </edge>
    <edge id="n_out" from="center" to="north" priority="1">
        <lane id="n_out_0" index="0" speed="13.89" length="192.80" shape="4.80,7.20 4.80,200.00"/>
        <lane id="n_out_1" index="1" speed="13.89" length="192.80" shape="1.60,7.20 1.60,200.00"/>
    </edge>
    <edge id="s_in" from="south" to="center" priority="1">
        <lane id="s_in_0" index="0" speed="13.89" length="192.80" shape="4.80,-200.00 4.80,-7.20"/>
        <lane id="s_in_1" index="1" speed="13.89" length="192.80" shape="1.60,-200.00 1.60,-7.20"/>
    </edge>
    <edge id="s_out" from="center" to="south" priority="1">
        <lane id="s_out_0" index="0" speed="13.89" length="192.80" shape="-4.80,-7.20 -4.80,-200.00"/>
        <lane id="s_out_1" index="1" speed="13.89" length="192.80" shape="-1.60,-7.20 -1.60,-200.00"/>
    </edge>
    <edge id="w_in" from="west" to="center" priority="3">
        <lane id="w_in_0" index="0" speed="13.89" length="189.60" shape="-200.00,-1.60 -10.40,-1.60"/>
    </edge>
    <edge id="w_out" from="center" to="west" priority="3">
        <lane id="w_out_0" index="0" speed="13.89" length="189.60" shape="-10.40,1.60 -200.00,1.60"/>
    </edge>

    <junction id="center" type="priority" x="0.00" y="0.00" incLanes="n_in_0 n_in_1 e_in_0 s_in_0 s_in_1 w_in_0" intLanes=":center_0_0 :center_1_0 :center_1_1 :center_3_0 :center_4_0 :center_5_0 :center_14_0 :center_7_0 :center_8_0 :center_8_1 :center_10_0 :center_11_0 :center_12_0 :center_15_0" shape="-6.40,7.20 6.40,7.20 6.84,4.98 7.40,4.20 8.18,3.64 9.18,3.31 10.40,3.20 10.40,-3.20 8.18,-3.64 7.40,-4.20 6.84,-4.98 6.51,-5.98 6.40,-7.20 -6.40,-7.20 -6.84,-4.98 -7.40,-4.20 -8.18,-3.64 -9.18,-3.31 -10.40,-3.20 -10.40,3.20 -8.18,3.64 -7.40,4.20 -6.84,4.98 -6.51,5.98">
        <request index="0"  response="00000000100000" foes="00010000100000" cont="0"/>
        <request index="1"  response="11100001100000" foes="11110001100000" cont="0"/>
        <request index="2"  response="11100001100000" foes="11110001100000" cont="0"/>
        <request index="3"  response="11001111100000" foes="11001111100000" cont="0"/>
        <request index="4"  response="00000000000000" foes="00001100000000" cont="0"/>
        <request index="5"  response="00000000000000" foes="10011100001111" cont="0"/>
        <request index="6"  response="01000000000000" foes="01011100001110" cont="1"/>
        <request index="7"  response="01000000000000" foes="01000000001000" cont="0"/>
        <request index="8"  response="11000001110000" foes="11000001111000" cont="0"/>
        <request index="9"  response="11000001110000" foes="11000001111000" cont="0"/>
        <request index="10" response="11000001100111" foes="11000001100111" cont="0"/>
        <request index="11" response="00000000000000" foes="00000000000110" cont="0"/>
        <request index="12" response="00000000000000" foes="00011111001110" cont="0"/>
        <request index="13" response="00000000100000" foes="00011100101110" cont="1"/>
    </junction>
    <junction id="east" type="dead_end" x="200.00" y="0.00" incLanes="e_out_0" intLanes="" shape="200.00,0.00 200.00,-3.20 200.00,0.00"/>
    <junction id="north" type="dead_end" x="0.00" y="200.00" incLanes="n_out_0 n_out_1" intLanes="" shape="0.00,200.00 6.40,200.00 0.00,200.00"/>
    <junction id="south" type="dead_end" x="0.00" y="-200.00" incLanes="s_out_0 s_out_1" intLanes="" shape="0.00,-200.00 -6.40,-200.00 0.00,-200.00"/>
    <junction id="west" type="dead_end" x="-200.00" y="0.00" incLanes="w_out_0" intLanes="" shape="-200.00,0.00 -200.00,3.20 -200.00,0.00"/>

    <junction id=":center_14_0" type="internal" x="4.89" y="0.94" incLanes=":center_6_0 w_in_0" intLanes=":center_1_0 :center_1_1 :center_3_0 :center_8_0 :center_8_1 :center_10_0 :center_11_0 :center_12_0"/>
    <junction id=":center_15_0" type="internal" x="-4.89" y="-0.94" incLanes=":center_13_0 e_in_0" intLanes=":center_1_0 :center_1_1 :center_3_0 :center_4_0 :center_5_0 :center_8_0 :center_8_1 :center_10_0"/>

    <connection from="e_in" to="n_out" fromLane="0" toLane="0" via=":center_4_0" dir="r" state="M"/>
    <connection from="e_in" to="w_out" fromLane="0" toLane="0" via=":center_5_0" dir="s" state="M"/>
    <connection from="e_in" to="s_out" fromLane="0" toLane="1" via=":center_6_0" dir="l" state="m"/>
    <connection from="n_in" to="w_out" fromLane="0" toLane="0" via=":center_0_0" dir="r" state="m"/>
    <connection from="n_in" to="s_out" fromLane="0" toLane="0" via=":center_1_0" dir="s" state="m"/>
    <connection from="n_in" to="s_out" fromLane="1" toLane="1" via=":center_1_1" dir="s" state="m"/>
    <connection from="n_in" to="e_out" fromLane="1" toLane="0" via=":center_3_0" dir="l" state="m"/>
    <connection from="s_in" to="e_out" fromLane="0" toLane="0" via=":center_7_0" dir="r" state="m"/>
    <connection from="s_in" to="n_out" fromLane="0" toLane="0" via=":center_8_0" dir="s" state="m"/>
    <connection from="s_in" to="n_out" fromLane="1" toLane="1" via=":center_8_1" dir="s" state="m"/>
    <connection from="s_in" to="w_out" fromLane="1" toLane="0" via=":center_10_0" dir="l" state="m"/>
    <connection from="w_in" to="s_out" fromLane="0" toLane="0" via=":center_11_0" dir="r" state="M"/>
    <connection from="w_in" to="e_out" fromLane="0" toLane="0" via=":center_12_0" dir="s" state="M"/>
    <connection from="w_in" to="n_out" fromLane="0" toLane="1" via=":center_13_0" dir="l" state="m"/>

    <connection from=":center_0" to="w_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":center_1" to="s_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":center_1" to="s_out" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":center_3" to="e_out" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":center_4" to="n_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":center_5" to="w_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":center_6" to="s_out" fromLane="0" toLane="1" via=":center_14_0" dir="l" state="m"/>
    <connection from=":center_14" to="s_out" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":center_7" to="e_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":center_8" to="n_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":center_8" to="n_out" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":center_10" to="w_out" fromLane="0" toLane="0" dir="l" state="M"/>
    <connection from=":center_11" to="s_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":center_12" to="e_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":center_13" to="n_out" fromLane="0" toLane="1" via=":center_15_0" dir="l" state="m"/>
    <connection from=":center_15" to="n_out" fromLane="0" toLane="1" dir="l" state="M"/>

</net>
