<?xml version="1.0" encoding="UTF-8"?>

<!-- generated on 2026-12-22T09:03:54.747306+00:00 by Eclipse SUMO netconvert 1.29.0
<netconvertConfiguration xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/netconvertConfiguration.xsd">

    <input>
        <node-files value="example.nod.xml"/>
        <edge-files value="example.edg.xml"/>
    </input>

    <output>
        <output-file value="example.net.xml"/>
    </output>

    <junctions>
        <no-turnarounds value="true"/>
    </junctions>

</netconvertConfiguration>
-->

<net version="1.20" junctionCornerDetail="5" limitTurnSpeed="5.50" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://sumo.dlr.de/xsd/net_file.xsd">

    <location netOffset="400.00,200.00" convBoundary="0.00,0.00,600.00,390.00" origBoundary="-400.00,-200.00,200.00,190.00" projParameter="!"/>

    <edge id=":C_0" function="internal">
        <lane id=":C_0_0" index="0" speed="8.18" length="12.55" shape="410.53,205.88 407.27,206.02 404.61,207.15 402.56,209.28 401.12,212.40"/>
    </edge>
    <edge id=":C_1" function="internal">
        <lane id=":C_1_0" index="0" speed="13.89" length="22.70" shape="410.53,205.88 387.92,203.04"/>
        <lane id=":C_1_1" index="1" speed="13.89" length="22.70" shape="410.84,202.69 388.40,199.88"/>
    </edge>
    <edge id=":C_3" function="internal">
        <lane id=":C_3_0" index="0" speed="9.11" length="5.59" shape="410.84,202.69 405.42,201.35"/>
    </edge>
    <edge id=":C_16" function="internal">
        <lane id=":C_16_0" index="0" speed="9.11" length="14.52" shape="405.42,201.35 401.90,198.59 400.30,194.42 400.60,188.84"/>
    </edge>
    <edge id=":C_4" function="internal">
        <lane id=":C_4_0" index="0" speed="6.30" length="9.04" shape="406.88,190.10 406.74,192.61 407.46,194.48 409.04,195.72 411.48,196.32"/>
    </edge>
    <edge id=":C_5" function="internal">
        <lane id=":C_5_0" index="0" speed="13.89" length="22.88" shape="406.88,190.10 405.57,196.38 404.39,201.35 403.01,206.28 401.12,212.40"/>
        <lane id=":C_5_1" index="1" speed="13.89" length="22.88" shape="403.74,189.47 402.45,195.70 401.30,200.56 399.95,205.36 398.06,211.44"/>
    </edge>
    <edge id=":C_7" function="internal">
        <lane id=":C_7_0" index="0" speed="9.78" length="5.11" shape="403.74,189.47 402.02,194.28"/>
    </edge>
    <edge id=":C_17" function="internal">
        <lane id=":C_17_0" index="0" speed="9.78" length="15.81" shape="402.02,194.28 401.85,194.75 398.67,198.24 394.18,199.95 388.40,199.88"/>
    </edge>
    <edge id=":C_8" function="internal">
        <lane id=":C_8_0" index="0" speed="7.23" length="10.96" shape="389.35,193.55 392.42,193.60 394.80,192.73 396.48,190.93 397.46,188.22"/>
    </edge>
    <edge id=":C_9" function="internal">
        <lane id=":C_9_0" index="0" speed="13.89" length="22.39" shape="389.35,193.55 411.48,196.32"/>
        <lane id=":C_9_1" index="1" speed="13.89" length="22.39" shape="388.87,196.71 411.16,199.51"/>
    </edge>
    <edge id=":C_11" function="internal">
        <lane id=":C_11_0" index="0" speed="9.04" length="4.27" shape="388.87,196.71 392.96,197.94"/>
    </edge>
    <edge id=":C_18" function="internal">
        <lane id=":C_18_0" index="0" speed="9.04" length="16.33" shape="392.96,197.94 394.40,198.38 397.78,201.39 399.00,205.74 398.06,211.44"/>
    </edge>
    <edge id=":C_12" function="internal">
        <lane id=":C_12_0" index="0" speed="6.19" length="9.05" shape="391.96,209.51 392.37,207.01 391.84,205.10 390.35,203.77 387.92,203.04"/>
    </edge>
    <edge id=":C_13" function="internal">
        <lane id=":C_13_0" index="0" speed="13.89" length="22.19" shape="391.96,209.51 393.82,203.54 395.11,198.97 396.20,194.34 397.46,188.22"/>
        <lane id=":C_13_1" index="1" speed="13.89" length="22.19" shape="395.01,210.48 396.88,204.45 398.20,199.76 399.32,195.02 400.60,188.84"/>
    </edge>
    <edge id=":C_15" function="internal">
        <lane id=":C_15_0" index="0" speed="10.54" length="5.21" shape="395.01,210.48 397.22,205.75"/>
    </edge>
    <edge id=":C_19" function="internal">
        <lane id=":C_19_0" index="0" speed="10.54" length="16.18" shape="397.22,205.75 397.47,205.22 400.98,201.64 405.54,199.73 411.16,199.51"/>
    </edge>
    <edge id=":W_0" function="internal">
        <lane id=":W_0_0" index="0" speed="12.50" length="0.80" shape="200.08,174.87 199.96,174.85 199.88,174.84 199.80,174.84 199.68,174.86"/>
        <lane id=":W_0_1" index="1" speed="12.50" length="0.80" shape="200.55,171.70 200.20,171.65 199.96,171.63 199.72,171.64 199.36,171.67"/>
    </edge>
    <edge id=":W_2" function="internal">
        <lane id=":W_2_0" index="0" speed="12.50" length="2.39" shape="198.73,165.30 199.55,165.23 200.12,165.21 200.68,165.25 201.50,165.37"/>
        <lane id=":W_2_1" index="1" speed="12.50" length="2.39" shape="199.05,168.49 199.63,168.43 200.04,168.42 200.44,168.45 201.03,168.54"/>
    </edge>

    <edge id="E_in" from="E" to="C" priority="-1">
        <lane id="E_in_0" index="0" speed="13.89" length="189.94" shape="599.52,224.78 410.53,205.88"/>
        <lane id="E_in_1" index="1" speed="13.89" length="189.94" shape="599.84,221.59 410.84,202.69"/>
    </edge>
    <edge id="E_out" from="C" to="E" priority="-1">
        <lane id="E_out_0" index="0" speed="13.89" length="189.94" shape="411.48,196.32 600.48,215.22"/>
        <lane id="E_out_1" index="1" speed="13.89" length="189.94" shape="411.16,199.51 600.16,218.41"/>
    </edge>
    <edge id="N_in" from="N" to="C" priority="-1">
        <lane id="N_in_0" index="0" speed="13.89" length="187.76" shape="335.42,388.55 391.96,209.51"/>
        <lane id="N_in_1" index="1" speed="13.89" length="187.76" shape="338.47,389.52 395.01,210.48"/>
    </edge>
    <edge id="N_out" from="C" to="N" priority="-1">
        <lane id="N_out_0" index="0" speed="13.89" length="187.76" shape="401.12,212.40 344.58,391.45"/>
        <lane id="N_out_1" index="1" speed="13.89" length="187.76" shape="398.06,211.44 341.53,390.48"/>
    </edge>
    <edge id="S_in" from="S" to="C" priority="-1">
        <lane id="S_in_0" index="0" speed="13.89" length="192.90" shape="444.71,0.94 406.88,190.10"/>
        <lane id="S_in_1" index="1" speed="13.89" length="192.90" shape="441.57,0.31 403.74,189.47"/>
    </edge>
    <edge id="S_out" from="C" to="S" priority="-1">
        <lane id="S_out_0" index="0" speed="13.89" length="192.90" shape="397.46,188.22 435.29,-0.94"/>
        <lane id="S_out_1" index="1" speed="13.89" length="192.90" shape="400.60,188.84 438.43,-0.31"/>
    </edge>
    <edge id="W2_in" from="W2" to="W" priority="-1">
        <lane id="W2_in_0" index="0" speed="11.11" length="200.20" shape="-0.48,185.22 198.73,165.30"/>
        <lane id="W2_in_1" index="1" speed="11.11" length="200.20" shape="-0.16,188.41 199.05,168.49"/>
    </edge>
    <edge id="W2_out" from="W" to="W2" priority="-1">
        <lane id="W2_out_0" index="0" speed="11.11" length="200.20" shape="199.68,174.86 0.48,194.78"/>
        <lane id="W2_out_1" index="1" speed="11.11" length="200.20" shape="199.36,171.67 0.16,191.59"/>
    </edge>
    <edge id="W_in" from="W" to="C" priority="-1">
        <lane id="W_in_0" index="0" speed="13.89" length="189.95" shape="201.50,165.37 389.35,193.55"/>
        <lane id="W_in_1" index="1" speed="13.89" length="189.95" shape="201.03,168.54 388.87,196.71"/>
    </edge>
    <edge id="W_out" from="C" to="W" priority="-1">
        <lane id="W_out_0" index="0" speed="13.89" length="189.95" shape="387.92,203.04 200.08,174.87"/>
        <lane id="W_out_1" index="1" speed="13.89" length="189.95" shape="388.40,199.88 200.55,171.70"/>
    </edge>

    <tlLogic id="C" type="static" programID="0" offset="0">
        <phase duration="42" state="GGGgrrrrGGGgrrrr"/>
        <phase duration="3"  state="yyyyrrrryyyyrrrr"/>
        <phase duration="42" state="rrrrGGGgrrrrGGGg"/>
        <phase duration="3"  state="rrrryyyyrrrryyyy"/>
    </tlLogic>

    <junction id="C" type="traffic_light" x="400.00" y="200.00" incLanes="E_in_0 E_in_1 S_in_0 S_in_1 W_in_0 W_in_1 N_in_0 N_in_1" intLanes=":C_0_0 :C_1_0 :C_1_1 :C_16_0 :C_4_0 :C_5_0 :C_5_1 :C_17_0 :C_8_0 :C_9_0 :C_9_1 :C_18_0 :C_12_0 :C_13_0 :C_13_1 :C_19_0" shape="410.37,207.47 411.64,194.73 409.52,194.08 408.85,193.45 408.45,192.64 408.32,191.62 408.44,190.41 395.89,187.90 394.76,190.52 393.83,191.35 392.66,191.87 391.24,192.08 389.58,191.97 387.69,204.62 389.75,205.38 390.35,206.02 390.67,206.85 390.69,207.85 390.44,209.03 402.64,212.89 404.34,209.62 405.52,208.53 406.92,207.81 408.53,207.46">
        <request index="0"  response="0000000000000000" foes="0000000001100000" cont="0"/>
        <request index="1"  response="1000000000000000" foes="1111100011100000" cont="0"/>
        <request index="2"  response="1000000010000000" foes="1111100011100000" cont="0"/>
        <request index="3"  response="1000011010000000" foes="1110011011100000" cont="1"/>
        <request index="4"  response="0000011000000000" foes="0000011000000000" cont="0"/>
        <request index="5"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="6"  response="0000111000001111" foes="1000111000001111" cont="0"/>
        <request index="7"  response="0110111000001110" foes="0110111000001110" cont="1"/>
        <request index="8"  response="0000000000000000" foes="0110000000000000" cont="0"/>
        <request index="9"  response="0000000010000000" foes="1110000011111000" cont="0"/>
        <request index="10" response="1000000010000000" foes="1110000011111000" cont="0"/>
        <request index="11" response="1000000010000110" foes="1110000011100110" cont="1"/>
        <request index="12" response="0000000000000110" foes="0000000000000110" cont="0"/>
        <request index="13" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="14" response="0000111100001110" foes="0000111110001110" cont="0"/>
        <request index="15" response="0000111001101110" foes="0000111001101110" cont="1"/>
    </junction>
    <junction id="E" type="dead_end" x="600.00" y="220.00" incLanes="E_out_0 E_out_1" intLanes="" shape="600.00,220.00 600.64,213.63 600.00,220.00"/>
    <junction id="N" type="dead_end" x="340.00" y="390.00" incLanes="N_out_0 N_out_1" intLanes="" shape="340.00,390.00 346.10,391.93 340.00,390.00"/>
    <junction id="S" type="dead_end" x="440.00" y="0.00" incLanes="S_out_0 S_out_1" intLanes="" shape="440.00,0.00 433.72,-1.26 440.00,0.00"/>
    <junction id="W" type="priority" x="200.00" y="170.00" incLanes="W_out_0 W_out_1 W2_in_0 W2_in_1" intLanes=":W_0_0 :W_0_1 :W_2_0 :W_2_1" shape="199.84,176.45 201.74,163.79 200.57,163.63 200.16,163.60 199.74,163.61 199.24,163.65 198.57,163.71">
        <request index="0" response="0000" foes="0000" cont="0"/>
        <request index="1" response="0000" foes="0000" cont="0"/>
        <request index="2" response="0000" foes="0000" cont="0"/>
        <request index="3" response="0000" foes="0000" cont="0"/>
    </junction>
    <junction id="W2" type="dead_end" x="0.00" y="190.00" incLanes="W2_out_0 W2_out_1" intLanes="" shape="0.00,190.00 0.64,196.37 0.00,190.00"/>

    <junction id=":C_16_0" type="internal" x="405.42" y="201.35" incLanes=":C_3_0 W_in_0 W_in_1" intLanes=":C_5_0 :C_5_1 :C_7_0 :C_8_0 :C_9_0 :C_9_1 :C_13_0 :C_13_1 :C_15_0"/>
    <junction id=":C_17_0" type="internal" x="402.02" y="194.28" incLanes=":C_7_0 N_in_0 N_in_1" intLanes=":C_1_0 :C_1_1 :C_3_0 :C_9_0 :C_9_1 :C_11_0 :C_12_0 :C_13_0 :C_13_1"/>
    <junction id=":C_18_0" type="internal" x="392.96" y="197.94" incLanes=":C_11_0 E_in_0 E_in_1" intLanes=":C_0_0 :C_1_0 :C_1_1 :C_5_0 :C_5_1 :C_7_0 :C_13_0 :C_13_1 :C_15_0"/>
    <junction id=":C_19_0" type="internal" x="397.22" y="205.75" incLanes=":C_15_0 S_in_0 S_in_1" intLanes=":C_1_0 :C_1_1 :C_3_0 :C_4_0 :C_5_0 :C_5_1 :C_9_0 :C_9_1 :C_11_0"/>

    <connection from="E_in" to="N_out" fromLane="0" toLane="0" via=":C_0_0" tl="C" linkIndex="0" dir="r" state="O"/>
    <connection from="E_in" to="W_out" fromLane="0" toLane="0" via=":C_1_0" tl="C" linkIndex="1" dir="s" state="O"/>
    <connection from="E_in" to="W_out" fromLane="1" toLane="1" via=":C_1_1" tl="C" linkIndex="2" dir="s" state="O"/>
    <connection from="E_in" to="S_out" fromLane="1" toLane="1" via=":C_3_0" tl="C" linkIndex="3" dir="l" state="o"/>
    <connection from="N_in" to="W_out" fromLane="0" toLane="0" via=":C_12_0" tl="C" linkIndex="12" dir="r" state="o"/>
    <connection from="N_in" to="S_out" fromLane="0" toLane="0" via=":C_13_0" tl="C" linkIndex="13" dir="s" state="o"/>
    <connection from="N_in" to="S_out" fromLane="1" toLane="1" via=":C_13_1" tl="C" linkIndex="14" dir="s" state="o"/>
    <connection from="N_in" to="E_out" fromLane="1" toLane="1" via=":C_15_0" tl="C" linkIndex="15" dir="l" state="o"/>
    <connection from="S_in" to="E_out" fromLane="0" toLane="0" via=":C_4_0" tl="C" linkIndex="4" dir="r" state="o"/>
    <connection from="S_in" to="N_out" fromLane="0" toLane="0" via=":C_5_0" tl="C" linkIndex="5" dir="s" state="o"/>
    <connection from="S_in" to="N_out" fromLane="1" toLane="1" via=":C_5_1" tl="C" linkIndex="6" dir="s" state="o"/>
    <connection from="S_in" to="W_out" fromLane="1" toLane="1" via=":C_7_0" tl="C" linkIndex="7" dir="l" state="o"/>
    <connection from="W2_in" to="W_in" fromLane="0" toLane="0" via=":W_2_0" dir="s" state="M"/>
    <connection from="W2_in" to="W_in" fromLane="1" toLane="1" via=":W_2_1" dir="s" state="M"/>
    <connection from="W_in" to="S_out" fromLane="0" toLane="0" via=":C_8_0" tl="C" linkIndex="8" dir="r" state="O"/>
    <connection from="W_in" to="E_out" fromLane="0" toLane="0" via=":C_9_0" tl="C" linkIndex="9" dir="s" state="O"/>
    <connection from="W_in" to="E_out" fromLane="1" toLane="1" via=":C_9_1" tl="C" linkIndex="10" dir="s" state="O"/>
    <connection from="W_in" to="N_out" fromLane="1" toLane="1" via=":C_11_0" tl="C" linkIndex="11" dir="l" state="o"/>
    <connection from="W_out" to="W2_out" fromLane="0" toLane="0" via=":W_0_0" dir="s" state="M"/>
    <connection from="W_out" to="W2_out" fromLane="1" toLane="1" via=":W_0_1" dir="s" state="M"/>

    <connection from=":C_0" to="N_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_1" to="W_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_1" to="W_out" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C_3" to="S_out" fromLane="0" toLane="1" via=":C_16_0" dir="l" state="m"/>
    <connection from=":C_16" to="S_out" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C_4" to="E_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_5" to="N_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_5" to="N_out" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C_7" to="W_out" fromLane="0" toLane="1" via=":C_17_0" dir="l" state="m"/>
    <connection from=":C_17" to="W_out" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C_8" to="S_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_9" to="E_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_9" to="E_out" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C_11" to="N_out" fromLane="0" toLane="1" via=":C_18_0" dir="l" state="m"/>
    <connection from=":C_18" to="N_out" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":C_12" to="W_out" fromLane="0" toLane="0" dir="r" state="M"/>
    <connection from=":C_13" to="S_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":C_13" to="S_out" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":C_15" to="E_out" fromLane="0" toLane="1" via=":C_19_0" dir="l" state="m"/>
    <connection from=":C_19" to="E_out" fromLane="0" toLane="1" dir="l" state="M"/>
    <connection from=":W_0" to="W2_out" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":W_0" to="W2_out" fromLane="1" toLane="1" dir="s" state="M"/>
    <connection from=":W_2" to="W_in" fromLane="0" toLane="0" dir="s" state="M"/>
    <connection from=":W_2" to="W_in" fromLane="1" toLane="1" dir="s" state="M"/>

</net>
