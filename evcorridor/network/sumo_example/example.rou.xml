<?xml version="1.0" encoding="UTF-8"?>
<!-- Demand on example.net.xml: vehicles with routes, trips with an origin and a destination only, and
     what the importer approximates (a departure on the second edge of a road) or leaves out (a
     departure on an exit road, a route that turns back). -->
<routes>
    <vType id="car" vClass="passenger"/>
    <vehicle id="n_to_s" type="car" depart="0.00"><route edges="N_in S_out"/></vehicle>
    <vehicle id="w_to_n" type="car" depart="2.00"><route edges="W2_in W_in N_out"/></vehicle>
    <trip id="e_to_w" type="car" depart="3.00" from="E_in" to="W2_out"/>
    <trip id="s_to_e" type="car" depart="5.00" from="S_in" to="E_out"/>
    <vehicle id="w_later_edge" type="car" depart="6.00"><route edges="W_in E_out"/></vehicle>
    <vehicle id="on_exit" type="car" depart="6.50"><route edges="S_out"/></vehicle>
    <vehicle id="back" type="car" depart="7.00"><route edges="N_in N_out"/></vehicle>
</routes>
