<?xml version="1.0" encoding="UTF-8"?>
<connections>
    <connection from="ramp" to="hw_acc" fromLane="0" toLane="0"/>
    <connection from="hw_in" to="hw_acc" fromLane="0" toLane="1"/>
    <connection from="hw_in" to="hw_acc" fromLane="1" toLane="2"/>
    <connection from="hw_acc" to="hw_out" fromLane="0" toLane="0"/>
    <connection from="hw_acc" to="hw_out" fromLane="1" toLane="0"/>
    <connection from="hw_acc" to="hw_out" fromLane="2" toLane="1"/>
</connections>
